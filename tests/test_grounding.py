import pytest

from sceneman_cli.errors import InputError
from sceneman_cli.language.grounding import (
    Grounder,
    ground_command,
    longest_common_substring,
    merge_fragments,
    phrases_from,
    rank,
)
from sceneman_cli.language.ner import Entity
from sceneman_cli.language.templates import load_templates
from sceneman_cli.scene import load_scene

from .conftest import box, table, write_json


@pytest.fixture(scope="module")
def phrases():
    return load_templates().phrase_table()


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


def test_general_terms_are_ambiguous_and_reported(kitchen, phrases):
    command = "put the juice next to the milk"
    _, grounding = ground_command(
        command, ents(command, REL="next to", TRG="juice", REF="milk"), kitchen, Grounder(phrases, 1)
    )
    assert grounding.ambiguous == {"target": ["orange_juice", "apple_juice"]}
    assert grounding.target.id in {"orange_juice", "apple_juice"}
    entities = ents(command, REL="next to", TRG="juice", REF="milk")
    picks = {ground_command(command, entities, kitchen, Grounder(phrases, s))[1].target.id for s in range(12)}
    assert picks == {"orange_juice", "apple_juice"}  # the seed decides


def test_target_and_references_are_distinct(kitchen, phrases):
    command = "put the tea next to the mint tea"
    _, grounding = ground_command(
        command, ents(command, REL="next to", TRG="tea", REF="mint tea"), kitchen, Grounder(phrases)
    )
    assert grounding.target.id == "apple_tea" and [r.id for r in grounding.references] == ["mint_tea"]
    assert "target" not in grounding.ambiguous


@pytest.mark.parametrize(
    "phrase, relation",
    [("on", "on_top"), ("on the", "on_top"), ("by", "close_to"), ("a bit closer to", "closer_to"),
     ("to the left side of", "left"), ("on the opposite side", "other_side"), ("nearer", "closer_to"),
     ("in between", "between"), ("in front", "in_front")],
)  # fmt: skip
def test_relation_phrases(phrases, phrase, relation):
    assert Grounder(phrases).relation(phrase)[0].id == relation


def test_errors_name_the_problem(kitchen, phrases):
    grounder = Grounder(phrases)
    with pytest.raises(
        InputError, match=r"no object matches 'teapot'; objects are: table \(table\), apple tea \(apple_tea\)"
    ):
        command = "put the teapot next to the milk"
        ground_command(command, ents(command, REL="next to", TRG="teapot", REF="milk"), kitchen, grounder)
    with pytest.raises(InputError, match="unknown relation 'inside of'; known relations: left, right"):
        grounder.relation("inside of")
    command = "put the milk between the mint tea"
    with pytest.raises(InputError, match="relation 'between' needs exactly 2 reference objects"):
        ground_command(command, ents(command, REL="between", TRG="milk", REF="mint tea"), kitchen, grounder)
    command = "put the table next to the milk"
    with pytest.raises(InputError, match="target 'table' .* is not movable"):
        ground_command(command, ents(command, REL="next to", TRG="table", REF="milk"), kitchen, grounder)
    with pytest.raises(InputError, match="empty command"):
        ground_command("  ", [], kitchen, grounder)


def test_fallback_reads_the_whole_command(kitchen, phrases):
    command = "Place the apple tea between the milk and the orange juice."
    parsed, grounding = ground_command(command, [], kitchen, Grounder(phrases))
    assert parsed.fallback == ["relation", "target", "references"]
    assert grounding.relation.id == "between" and grounding.target.id == "apple_tea"
    assert [r.id for r in grounding.references] == ["milk", "orange_juice"]
    with pytest.raises(InputError, match="no relation phrase in 'hello there'"):
        ground_command("hello there", [], kitchen, Grounder(phrases))


def test_stray_entities_are_passed_over(kitchen, phrases):
    command = "Let's put the milk next to the mint tea"
    entities = ents(command, TRG=["Let's", "milk"], REL="next to", REF="mint tea")
    parsed = phrases_from(command, entities, phrases, [(o.id, o.name) for o in kitchen.objects])
    assert parsed.target == "milk"
    merged = merge_fragments(
        "the spool of twine", [Entity("TRG", "spool of", 4, 12), Entity("REF", "twine", 13, 18)]
    )
    assert [(e.label, e.text) for e in merged] == [("TRG", "spool of twine")]


def test_reference_fragments_of_the_target_are_dropped(kitchen, phrases):
    command = "put the mint tea next to the milk"
    entities = [
        Entity("TRG", "mint tea", 8, 16),
        Entity("REF", "mint", 8, 12),  # overlapping fragment, as a confused NER might produce
        Entity("REL", "next to", 17, 24),
        Entity("REF", "milk", 29, 33),
    ]
    _, grounding = ground_command(command, entities, kitchen, Grounder(phrases))
    assert grounding.target.id == "mint_tea" and [r.id for r in grounding.references] == ["milk"]
    assert grounding.dropped == ["mint"]
    with pytest.raises(InputError, match="'mint' can only be mint_tea, which another phrase already names"):
        ground_command(command, entities[:3], kitchen, Grounder(phrases))


def test_furniture_does_not_win_a_tie_for_the_target(tmp_path, phrases):
    objects = [
        dict(table(), name="wooden table"),
        box("crate", 0.2, 0.5, name="wooden crate"),
        box("mug", -0.2, 0.5),
    ]
    scene = load_scene(write_json(tmp_path / "s.json", {"objects": objects}))
    command = "put the wooden thing next to the mug"
    for seed in range(6):
        entities = ents(command, TRG="wooden thing", REL="next to", REF="mug")
        _, grounding = ground_command(command, entities, scene, Grounder(phrases, seed))
        assert grounding.target.id == "crate" and "target" not in grounding.ambiguous


def test_a_phrase_never_falls_back_to_a_weaker_match(kitchen, phrases):
    command = "put the apple tea left of the apple tea"
    entities = [
        Entity("TRG", "apple tea", 8, 17),
        Entity("REL", "left of", 18, 25),
        Entity("REF", "apple tea", 30, 39),
    ]
    with pytest.raises(
        InputError, match="'apple tea' can only be apple_tea, which another phrase already names"
    ):
        ground_command(command, entities, kitchen, Grounder(phrases))
