import pytest

from sceneman_cli.errors import InputError
from sceneman_cli.language.grounding import longest_common_substring, merge_fragments, phrases_from, rank
from sceneman_cli.language.ner import Entity
from sceneman_cli.language.pipeline import CommandParser
from sceneman_cli.language.templates import load_templates
from sceneman_cli.scene import load_scene

from .conftest import box, table, write_json


@pytest.fixture(scope="module")
def phrases():
    return load_templates().phrase_table()


@pytest.fixture(scope="module")
def parser():
    return CommandParser()


def ground(parser, scene, command, entities=(), seed=0):
    """Scene-aware grounding with the given NER entities (none: the scene alone finds the words)."""
    return parser.parse(command, scene, list(entities), seed=seed).grounding


@pytest.fixture
def kitchen(tmp_path):
    objects = [
        table(),
        box("apple_tea", -0.3, 0.4, name="apple tea"),
        box("mint_tea", 0.0, 0.4, name="mint tea"),
        box("orange_juice", 0.3, 0.4, name="orange juice"),
        box("apple_juice", 0.3, 0.7, name="apple juice"),
        box("milk", -0.3, 0.7),
    ]
    return load_scene(write_json(tmp_path / "kitchen.json", {"objects": objects}))


def ents(command: str, **phrases) -> list[Entity]:
    """Entities for the given label=phrase(s), found in the command."""
    out = []
    for label, values in phrases.items():
        for value in [values] if isinstance(values, str) else values:
            start = command.index(value)
            out.append(Entity(label, value, start, start + len(value)))
    return out


def test_longest_common_substring_is_word_aligned():
    assert longest_common_substring("juice", "orange juice") == "juice"
    assert longest_common_substring("the tea", "apple tea") == "tea"
    assert longest_common_substring("teas", "mint tea") == "tea"
    assert longest_common_substring("ahead", "headphones") == ""
    assert longest_common_substring("come forward", "tuning fork") == ""


def test_rank_discards_short_matches_and_orders_by_length(kitchen):
    names = [(o.id, o.name) for o in kitchen.objects]
    assert [h.id for h in rank("the apple tea", names)][:1] == ["apple_tea"]
    assert rank("the apple tea", names)[1].score == len("apple")
    assert rank("xy", names) == []


def test_general_terms_are_ambiguous_and_reported(kitchen, parser):
    command = "put the juice next to the milk"
    grounding = ground(parser, kitchen, command, seed=1)
    assert sorted(grounding.ambiguous["target"]) == ["apple_juice", "orange_juice"]
    assert grounding.target.id in {"orange_juice", "apple_juice"} and grounding.target.kind == "partial"
    picks = {ground(parser, kitchen, command, seed=s).target.id for s in range(12)}
    assert picks == {"orange_juice", "apple_juice"}  # the seed decides


def test_target_and_references_are_distinct(kitchen, parser):
    grounding = ground(parser, kitchen, "put the tea next to the mint tea")
    assert grounding.target.id == "apple_tea" and [r.id for r in grounding.references] == ["mint_tea"]
    assert "target" not in grounding.ambiguous


@pytest.mark.parametrize(
    "phrase, relation",
    [("on", "on_top"), ("on the", "on_top"), ("by", "close_to"), ("a bit closer to", "closer_to"),
     ("to the left side of", "left"), ("on the opposite side", "other_side"), ("nearer", "closer_to"),
     ("in between", "between"), ("in front", "in_front")],
)  # fmt: skip
def test_relation_phrases(parser, phrase, relation):
    assert parser.relations.match(phrase).relation == relation


def test_errors_name_the_problem(kitchen, parser):
    with pytest.raises(
        InputError, match=r"no object matches 'teapot'; objects are: table \(table\), apple tea \(apple_tea\)"
    ):
        ground(parser, kitchen, "put the teapot next to the milk", [Entity("TRG", "teapot", 8, 14)])
    with pytest.raises(InputError, match="no known relation phrase in 'put the milk inside of the mint tea'"):
        ground(parser, kitchen, "put the milk inside of the mint tea")
    with pytest.raises(InputError, match="relation 'between' needs exactly 2 reference objects"):
        ground(parser, kitchen, "put the milk between the mint tea")
    with pytest.raises(InputError, match="target 'table' .* is not movable"):
        ground(parser, kitchen, "put the table next to the milk")
    with pytest.raises(InputError, match="empty command"):
        ground(parser, kitchen, "  ")


def test_the_scene_finds_the_words_without_the_ner(kitchen, parser):
    grounding = ground(parser, kitchen, "Place the apple tea between the milk and the orange juice.")
    assert grounding.relation.id == "between" and grounding.target.id == "apple_tea"
    assert [r.id for r in grounding.references] == ["milk", "orange_juice"]
    assert grounding.relation.kind == "exact" and grounding.target.kind == "exact"


def test_stray_entities_are_passed_over(kitchen, parser, phrases):
    command = "Let's put the milk next to the mint tea"
    entities = ents(command, TRG=["Let's", "milk"], REL="next to", REF="mint tea")
    assert ground(parser, kitchen, command, entities).target.id == "milk"
    # without a scene the NER's phrases are read, passing over the ones that name nothing
    parsed = phrases_from(command, entities, phrases, [(o.id, o.name) for o in kitchen.objects])
    assert parsed.target == "milk"
    merged = merge_fragments(
        "the spool of twine", [Entity("TRG", "spool of", 4, 12), Entity("REF", "twine", 13, 18)]
    )
    assert [(e.label, e.text) for e in merged] == [("TRG", "spool of twine")]


def test_a_reference_naming_only_the_target_is_dropped(kitchen, parser):
    grounding = ground(parser, kitchen, "put the mint tea among the milk, the mint tea and the apple tea")
    assert grounding.target.id == "mint_tea"
    assert [r.id for r in grounding.references] == ["milk", "apple_tea"] and grounding.dropped == ["mint tea"]


def test_furniture_does_not_win_a_tie_for_the_target(tmp_path, parser):
    objects = [
        dict(table(), name="tea table"),
        box("tea_box", 0.2, 0.5, name="tea box"),
        box("mug", -0.2, 0.5),
    ]
    scene = load_scene(write_json(tmp_path / "s.json", {"objects": objects}))
    for seed in range(6):
        grounding = ground(parser, scene, "put the tea next to the mug", seed=seed)
        assert grounding.target.id == "tea_box" and "target" not in grounding.ambiguous


def test_a_phrase_never_falls_back_to_a_weaker_match(kitchen, parser):
    with pytest.raises(
        InputError, match="'apple tea' can only be apple_tea, which another phrase already names"
    ):
        ground(parser, kitchen, "put the apple tea left of the apple tea")


def test_relation_phrases_stop_at_the_next_noun(tmp_path, parser):
    scene = load_scene(write_json(tmp_path / "s.json", {"objects": [table(), box("milk", 0, 0.5)]}))
    grounding = ground(parser, scene, "put the milk on the table", [Entity("REL", "on the table", 13, 25)])
    assert grounding.relation.id == "on_top" and grounding.relation.matched == "on"
    assert [r.id for r in grounding.references] == ["table"]


def test_a_compound_command_grounds_every_relation_with_its_own_references(kitchen, parser):
    command = "put the milk left of the mint tea and close to the orange juice"
    grounding = ground(parser, kitchen, command)
    assert (grounding.relation.id, grounding.target.id, [r.id for r in grounding.references]) == (
        "left", "milk", ["mint_tea"])  # fmt: skip
    [(relation, references)] = grounding.also
    assert (relation.id, [r.id for r in references]) == ("close_to", ["orange_juice"])
    phrases = parser.parse(command, kitchen, []).phrases.to_dict()
    assert phrases["also"] == [{"relation": "close to", "references": ["orange juice"]}]

    commas = ground(parser, kitchen, "place the milk in front of the apple tea, next to the mint tea")
    assert [(c.id, [r.id for r in refs]) for c, refs in commas.also] == [("close_to", ["mint_tea"])]
    two = ground(
        parser, kitchen, "put the milk left of the orange juice and between the apple tea and mint tea"
    )
    assert two.relation.id == "left" and [r.id for r in two.also[0][1]] == ["apple_tea", "mint_tea"]


def test_a_compound_command_may_say_its_relations_first_and_its_target_last(kitchen, parser):
    grounding = ground(
        parser, kitchen, "left of the mint tea and close to the orange juice: that's where the milk goes"
    )
    assert (grounding.relation.id, grounding.target.id, [r.id for r in grounding.references]) == (
        "left", "milk", ["mint_tea"])  # fmt: skip
    assert [(c.id, [r.id for r in refs]) for c, refs in grounding.also] == [("close_to", ["orange_juice"])]


def test_one_relation_with_a_list_of_references_is_not_a_compound_command(kitchen, parser):
    grounding = ground(parser, kitchen, "put the milk between the apple tea and the mint tea")
    assert grounding.relation.id == "between" and grounding.also == []
    assert [r.id for r in grounding.references] == ["apple_tea", "mint_tea"]
    assert "also" not in grounding.to_dict()


def test_a_further_relation_must_have_the_references_its_relation_takes(kitchen, parser):
    with pytest.raises(InputError, match="between"):
        ground(parser, kitchen, "put the milk left of the orange juice and between the apple tea")


def test_a_relation_said_again_after_a_correction_replaces_the_first(kitchen, parser):
    grounding = ground(
        parser, kitchen, "put the milk on top of the mint tea? no wait, on top of the apple tea"
    )
    assert (grounding.relation.id, [r.id for r in grounding.references], grounding.also) == (
        "on_top", ["apple_tea"], [])  # fmt: skip
    fixed = ground(parser, kitchen, "put the milk left of the mint tea... no, behind the orange juice")
    assert (fixed.relation.id, [r.id for r in fixed.references]) == ("behind", ["orange_juice"])
    kept = ground(parser, kitchen, "put the milk left of the mint tea and not far from the orange juice")
    assert [(c.id, [r.id for r in refs]) for c, refs in kept.also] == [("close_to", ["orange_juice"])]


def test_the_furniture_a_command_puts_the_target_on_is_no_further_relation(kitchen, parser):
    for command in (
        "put the milk left of the mint tea on the table",
        "put the milk on the table left of the mint tea",
    ):
        grounding = ground(parser, kitchen, command)
        assert (grounding.relation.id, [r.id for r in grounding.references], grounding.also) == (
            "left", ["mint_tea"], [])  # fmt: skip
    assert ground(parser, kitchen, "put the milk on the table").relation.id == "on_top"


def clauses_of(grounding) -> list[tuple[str, list[str]]]:
    return [(grounding.relation.id, [r.id for r in grounding.references])] + [
        (c.id, [r.id for r in refs]) for c, refs in grounding.also
    ]


def test_a_pronoun_in_a_reference_slot_is_the_object_named_last(kitchen, parser):
    grounding = ground(
        parser, kitchen, "put the milk behind the apple tea, left of the orange juice and close to it"
    )
    assert clauses_of(grounding) == [("behind", ["apple_tea"]), ("left", ["orange_juice"]),
                                     ("close_to", ["orange_juice"])]  # fmt: skip
    pronoun = grounding.also[1][1][0]
    assert (pronoun.matched, pronoun.kind) == ("it", "pronoun")
    # never the target: "it" skips the milk; "them" and "both" take a list or a plural, not one object
    assert clauses_of(ground(parser, kitchen, "put the milk left of the mint tea and close to it"))[1] == (
        "close_to", ["mint_tea"])  # fmt: skip
    listed = ground(
        parser, kitchen, "put the milk between the apple tea and the mint tea and in front of them"
    )
    assert clauses_of(listed)[1] == ("in_front", ["apple_tea", "mint_tea"])
    plural = ground(
        parser, kitchen, "put the milk left of the juices, behind the apple tea and close to both"
    )
    assert sorted(clauses_of(plural)[2][1]) == ["apple_juice", "orange_juice"]


def test_a_pronoun_means_the_object_chosen_for_what_it_refers_to(kitchen, parser):
    for seed in range(4):  # "the juice" is either juice: "it" is whichever was picked
        grounding = ground(parser, kitchen, "put the milk left of the juice and close to it", seed=seed)
        (_, [chosen]), (_, [meant]) = clauses_of(grounding)
        assert meant == chosen and grounding.ambiguous["references[0]"] == ["orange_juice", "apple_juice"]


@pytest.mark.parametrize(
    "command",
    [
        "put the milk left of the mint tea, keeping it close to the orange juice",
        "put the milk left of the mint tea and keep it close to the orange juice",
        "put the milk left of the mint tea; it should also be close to the orange juice",
        "put the milk left of the mint tea, it should also be close to the orange juice",
    ],
)
def test_a_pronoun_outside_a_reference_slot_is_the_target_and_no_relation_word(kitchen, parser, command):
    # "it close to" is two edits from "in closer to": a pronoun is never part of a relation phrase
    grounding = ground(parser, kitchen, command)
    assert grounding.target.id == "milk"
    assert clauses_of(grounding) == [("left", ["mint_tea"]), ("close_to", ["orange_juice"])]


def test_a_pronoun_with_nothing_to_refer_to_is_no_object(kitchen, parser):
    with pytest.raises(InputError, match="no object matches 'it'"):
        ground(parser, kitchen, "put the milk close to it")


def test_a_pronoun_is_never_corrected_into_a_name(tmp_path, parser):
    # "both" is one edit from "bath": it refers back to the soap and the towel, not to the bath mat
    objects = [table(), box("bath_mat", -0.3, 0.4, name="bath mat"), box("soap", 0.0, 0.4)]
    objects += [box("towel", 0.3, 0.4), box("sponge", 0.3, 0.7)]
    scene = load_scene(write_json(tmp_path / "bath.json", {"objects": objects}))
    grounding = ground(parser, scene, "put the sponge between the soap and the towel and close to both")
    assert clauses_of(grounding) == [("between", ["soap", "towel"]), ("close_to", ["soap", "towel"])]


def relations_of(grounding) -> list[tuple[str, list[str]]]:
    clauses = [(grounding.relation, grounding.references), *grounding.also]
    return [(relation.id, [r.id for r in refs]) for relation, refs in clauses]


@pytest.mark.parametrize(
    "command, relations",
    [
        ("put the milk on the mint tea's left", [("left", ["mint_tea"])]),
        ("set the milk to the apple juice's right-hand side", [("right", ["apple_juice"])]),
        ("place the milk at the orange juice's front, near the apple tea",
         [("in_front", ["orange_juice"]), ("close_to", ["apple_tea"])]),
        ("put the milk behind the apple tea and at the mint tea's back",
         [("behind", ["apple_tea"]), ("behind", ["mint_tea"])]),
    ],
)  # fmt: skip
def test_a_side_said_with_a_possessive_is_that_side_of_its_owner(kitchen, parser, command, relations):
    grounding = ground(parser, kitchen, command)
    assert grounding.target.id == "milk" and relations_of(grounding) == relations


def test_a_possessive_that_rephrases_no_known_phrase_is_no_relation(kitchen, parser):
    for command in ["put the milk on the mint tea's back", "put the milk on the mint tea's lid"]:
        with pytest.raises(InputError, match="no object matches"):  # no "on the back of"; a lid is no side
            ground(parser, kitchen, command)
