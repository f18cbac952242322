"""Commands as people say them: scene-aware mentions, plurals, typos, closed-class relation phrases."""

import pytest

from sceneman_cli.errors import InputError
from sceneman_cli.language.mentions import singular
from sceneman_cli.language.pipeline import CommandParser
from sceneman_cli.language.relation_phrases import RelationMatcher
from sceneman_cli.language.templates import load_templates
from sceneman_cli.scene import load_scene

from .conftest import box, cylinder, table, write_json


@pytest.fixture(scope="module")
def parser():
    return CommandParser()


@pytest.fixture(scope="module")
def matcher():
    return RelationMatcher(load_templates().phrase_table())


@pytest.fixture(scope="module")
def desk(tmp_path_factory):
    objects = [
        table(),
        box("table_lamp", -0.4, 0.8, size=(0.12, 0.12, 0.3), name="table lamp"),
        cylinder("candle_red", -0.2, 0.4), cylinder("candle_white", 0.2, 0.4),
        box("jam_jar", -0.3, 0.6, size=(0.07, 0.07, 0.09), name="jam jar"),
        box("honey_jar", 0.0, 0.6, size=(0.07, 0.07, 0.09), name="honey jar"),
        box("pickle_jar", 0.3, 0.6, size=(0.07, 0.07, 0.09), name="pickle jar"),
        box("mustard", 0.4, 0.9, size=(0.05, 0.05, 0.15), name="mustard bottle"),
        box("glass_vase", 0.1, 0.9, size=(0.1, 0.1, 0.25), name="glass vase"),
        box("wine_glass", -0.1, 0.9, size=(0.07, 0.07, 0.15), name="wine glass"),
        box("water_glass", 0.25, 0.25, size=(0.07, 0.07, 0.12), name="water glass"),
        box("place_mat", 0.45, 0.3, size=(0.2, 0.15, 0.005), name="place mat"),
    ]  # fmt: skip
    for obj in objects[2:4]:
        obj["name"] = "candle"
    path = tmp_path_factory.mktemp("desk") / "desk.json"
    return load_scene(write_json(path, {"objects": objects}))


def ground(parser, scene, command):
    parsed = parser.parse(command, scene)
    g = parsed.grounding
    return g.relation.id, g.target.id, sorted(r.id for r in g.references), parsed.to_dict()


def test_longest_name_wins_so_a_table_lamp_is_not_the_table(parser, desk):
    relation, target, refs, out = ground(parser, desk, "move the table lamp next to the honey jar")
    assert (relation, target, refs) == ("close_to", "table_lamp", ["honey_jar"])
    assert out["grounding"]["target"]["kind"] == "exact"


@pytest.mark.parametrize(
    "command, relation, refs, kind",
    [
        ("put the mustard bottle among the jars", "among", ["honey_jar", "jam_jar", "pickle_jar"], "plural"),
        ("put the wine glass between the two candles", "between", ["candle_red", "candle_white"],
         "plural"),
        ("set the mustard bottle between both candles", "between", ["candle_red", "candle_white"],
         "plural"),
        ("put the mustard among the glasses and the vase", "among",
         ["glass_vase", "water_glass", "wine_glass"], "plural"),
    ],
)  # fmt: skip
def test_plurals_name_every_object_with_that_head(parser, desk, command, relation, refs, kind):
    got_relation, _, got_refs, out = ground(parser, desk, command)
    assert (got_relation, got_refs) == (relation, refs)
    assert out["grounding"]["references"][0]["kind"] == kind


def test_a_count_must_match(parser, desk):
    with pytest.raises(InputError, match=r"'jars': 3 objects match \(.*\), not 2"):
        parser.parse("put the mustard bottle between the two jars", desk)


@pytest.mark.parametrize(
    "command, relation",
    [
        ("put the honey jar lfet of the jam jar", "left"),
        ("put the honey jar ontop of the jam jar", "on_top"),
        ("put the mustard bottle bewteen the jam jar and the pickle jar", "between"),
        ("put the honey jar on the rigth side of the jam jar", "right"),
        ("put the honey jar a bit closr to the jam jar", "closer_to"),
        ("put the honey jar not far from the jam jar", "close_to"),  # longest phrase, not "far from"
    ],
)
def test_relation_typos_and_longest_phrases(parser, desk, command, relation):
    got, *_, out = ground(parser, desk, command)
    assert got == relation
    assert out["grounding"]["relation"]["kind"] in ("exact", "fuzzy")


def test_a_dynamic_typo_is_never_silently_static(matcher):
    # "closr to" is one edit from both "closer to" and "close to": an error naming both, not a guess
    with pytest.raises(InputError, match=r"unclear: 'close to' \(close_to\) or 'closer to' \(closer_to\)"):
        matcher.match("move the cup closr to the jar", [(9, 12), (26, 29)])


@pytest.mark.parametrize(
    "command, words",
    [
        ("put the honey jar on the near side of the jam jar", "near side of"),
        ("put the honey jar on the other end of the jam jar", "on the other end of"),
    ],
)
def test_unknown_phrasings_sharing_a_word_are_errors_not_fallbacks(parser, desk, command, words):
    with pytest.raises(InputError, match=f"unknown relation phrase '.*{words}'"):
        parser.parse(command, desk)


def test_no_relation_phrase_names_the_words(parser, desk):
    with pytest.raises(
        InputError, match=r"no known relation phrase .*between 'honey jar' and 'jam jar': 'inside of the'"
    ):
        parser.parse("put the honey jar inside of the jam jar", desk)


def test_object_typos_within_a_bounded_edit_distance(parser, desk):
    relation, target, refs, out = ground(parser, desk, "put the mustrad bottle behind the hony jar")
    assert (relation, target, refs) == ("behind", "mustard", ["honey_jar"])
    assert (
        out["grounding"]["target"]["kind"] == "fuzzy" and out["grounding"]["references"][0]["kind"] == "fuzzy"
    )
    assert out["grounding"]["target"]["corrected"] == {"mustrad": "mustard"}
    with pytest.raises(InputError, match="no object matches"):
        parser.parse("put the mxstxxd behind the honey jar", desk)  # too far from any name


def test_template_words_are_never_corrected_into_names(parser, desk):
    # "place" is one edit from "plate"-like names; here the scene has a place mat: "place" stays a verb
    relation, target, refs, _ = ground(parser, desk, "place the honey jar on the place mat")
    assert (relation, target, refs) == ("on_top", "honey_jar", ["place_mat"])


def test_word_orders(parser, desk):
    assert ground(parser, desk, "next to the jam jar, put the honey jar")[:3] == (
        "close_to",
        "honey_jar",
        ["jam_jar"],
    )
    got = ground(parser, desk, "take the honey jar from the lamp and put it left of the pickle jar")
    assert got[:3] == ("left", "honey_jar", ["pickle_jar"]) and got[3]["ignored"] == ["lamp"]


def test_singular():
    words = ["cups", "glasses", "boxes", "berries", "knives", "tomatoes", "glass", "bus"]
    assert [singular(w) for w in words] == ["cup", "glass", "box", "berry", "knife", "tomato", "glass", "bus"]


@pytest.fixture(scope="module")
def craft_desk(tmp_path_factory):
    names = [
        "yellow pencil",
        "pencil cup",
        "sticky note pad",
        "box of paper clips",
        "cake box",
        "bird feeder",
    ]
    objects = [table()] + [
        box(name.replace(" ", "_"), -0.5 + 0.2 * i, 0.5, name=name) for i, name in enumerate(names)
    ]
    return load_scene(write_json(tmp_path_factory.mktemp("craft") / "craft.json", {"objects": objects}))


def test_a_head_noun_names_the_objects_it_heads(parser, craft_desk):
    for seed in range(3):  # "pencil" heads the yellow pencil and only qualifies the pencil cup
        parsed = parser.parse("put the pencil left of the cake box", craft_desk, seed=seed)
        assert parsed.grounding.target.id == "yellow_pencil" and "target" not in parsed.grounding.ambiguous
    # in "X of Y" both X and Y are heads: a box of paper clips is one of the boxes
    assert ground(parser, craft_desk, "put the pencil cup between the boxes")[2] == [
        "box_of_paper_clips", "cake_box"]  # fmt: skip


def test_a_plural_of_words_that_are_no_head_names_one_object_when_it_is_several_words(parser, craft_desk):
    command = "move the sticky notes so they're left of the pencil cup"
    assert ground(parser, craft_desk, command)[:3] == ("left", "sticky_note_pad", ["pencil_cup"])
    with pytest.raises(InputError, match="no object matches 'birds'"):  # one word: birds, not a feeder
        parser.parse("put the birds left of the pencil cup", craft_desk)


def test_a_name_word_that_ends_in_s_as_the_name_spells_it_is_no_plural(parser, tmp_path):
    names = ["lens hood", "canvas tote", "pencil cup", "cake box"]
    objects = [table()] + [
        box(name.replace(" ", "_"), -0.5 + 0.3 * i, 0.5, name=name) for i, name in enumerate(names)
    ]
    scene = load_scene(write_json(tmp_path / "studio.json", {"objects": objects}))
    command = "set the pencil cup among the lens, the canvas and the cake box"
    assert ground(parser, scene, command)[:3] == (
        "among",
        "pencil_cup",
        ["cake_box", "canvas_tote", "lens_hood"],
    )
    assert ground(parser, scene, "put the cake box between the canvas and the lens")[2] == [
        "canvas_tote", "lens_hood"]  # fmt: skip


@pytest.fixture(scope="module")
def spools(tmp_path_factory):
    objects = [table(), cylinder("spool_red", -0.2, 0.6), cylinder("spool_blue", 0.0, 0.6),
               cylinder("spool_white", 0.2, 0.6), box("thimble", 0.3, 0.3, size=(0.02, 0.02, 0.025)),
               box("button_tin", -0.3, 0.3, size=(0.1, 0.1, 0.04), name="button tin")]  # fmt: skip
    for obj in objects[1:4]:
        obj["name"] = f"{obj['id'].split('_')[1]} spool"  # the colour words alone name no object
    return load_scene(write_json(tmp_path_factory.mktemp("spools") / "spools.json", {"objects": objects}))


@pytest.mark.parametrize(
    "command, relation, refs",
    [
        ("put the thimble between the red and the blue spool", "between", ["spool_blue", "spool_red"]),
        ("set the thimble among the red, the white and the blue spool", "among",
         ["spool_blue", "spool_red", "spool_white"]),
        ("put the thimble between two of the spools, the blue one and the white one", "between",
         ["spool_blue", "spool_white"]),
        # "on the right," says which spools, not where the thimble goes
        ("thimble bewteen the two spools on the right, the blue one and the white one", "between",
         ["spool_blue", "spool_white"]),
        ("place the button tin left of both spools, the red and the blue one", "left",
         ["spool_blue", "spool_red"]),
    ],
)  # fmt: skip
def test_a_head_noun_said_once_or_as_one_is_shared(parser, spools, command, relation, refs):
    got_relation, target, got_refs, out = ground(parser, spools, command)
    assert (got_relation, got_refs) == (relation, refs) and target in ("thimble", "button_tin")
    assert "elided" in [r["kind"] for r in out["grounding"]["references"]]


def test_one_without_words_that_narrow_it_is_no_mention(parser, spools):
    # "that one" stays a pronoun (the spool named before), "the one" names nothing of its own
    relation, target, refs, _ = ground(
        parser, spools, "take the red spool and put that one near the button tin"
    )
    assert (relation, target, refs) == ("close_to", "spool_red", ["button_tin"])
    with pytest.raises(InputError):
        ground(parser, spools, "put the thimble beside the one")


@pytest.fixture(scope="module")
def railway(tmp_path_factory):
    objects = [
        table(),
        box("track_board", -0.3, 0.7, size=(0.4, 0.3, 0.02), name="track layout board"),
        box("track_box", 0.3, 0.8, size=(0.2, 0.12, 0.06), name="box of track pieces"),
        box("coffee_mug", 0.0, 0.35, size=(0.08, 0.08, 0.1), name="blue coffee mug"),
        box("goods_wagon", 0.2, 0.5, size=(0.12, 0.04, 0.05), name="red goods wagon"),
        box("tweezers", 0.4, 0.4, size=(0.01, 0.12, 0.01), name="pair of tweezers"),
        box("ruler", 0.45, 0.6, size=(0.03, 0.3, 0.002), name="steel ruler"),
        box("locomotive", -0.1, 0.6, size=(0.15, 0.04, 0.06), name="green steam locomotive"),
    ]
    return load_scene(write_json(tmp_path_factory.mktemp("railway") / "railway.json", {"objects": objects}))


def test_a_head_noun_is_never_read_as_part_of_a_relation_phrase(parser, railway):
    # "mug in front of" is two edits from "up in front of"; the mug is the head of "blue coffee mug"
    parsed = parser.parse("move the blue mug in front of the goods wagon and next to the tweezers", railway)
    g = parsed.grounding
    assert (g.relation.id, g.target.id, [r.id for r in g.references]) == (
        "in_front",
        "coffee_mug",
        ["goods_wagon"],
    )
    assert [(c.id, [r.id for r in refs]) for c, refs in g.also] == [("close_to", ["tweezers"])]


def test_words_of_one_name_said_in_another_order_name_it(parser, railway):
    relation, target, refs, out = ground(parser, railway, "the tweezers far from the track box")
    assert (relation, target, refs) == ("far_from", "tweezers", ["track_box"])
    assert out["grounding"]["references"][0]["matched"] == "track box"


def test_the_rest_of_a_noun_phrase_named_by_part_of_it_does_not_end_a_list(parser, railway):
    relation, target, refs, _ = ground(
        parser, railway, "set the ruler between the steam engine and the goods wagon"
    )
    assert (relation, target, refs) == ("between", "ruler", ["goods_wagon", "locomotive"])


def test_a_clipped_word_after_a_determiner_names_the_one_name_word_it_starts(parser, railway):
    relation, target, refs, out = ground(parser, railway, "put the ruler behind the loco")
    assert (relation, target, refs) == ("behind", "ruler", ["locomotive"])
    assert out["grounding"]["references"][0]["corrected"] == {"loco": "locomotive"}
    with pytest.raises(InputError, match="no object matches 'loco'"):
        ground(parser, railway, "put the ruler behind loco")


@pytest.mark.parametrize(
    "command, relation, target, refs",
    [
        ("put the thimble in front of the spool, the white one", "in_front", "thimble", ["spool_white"]),
        ("place the button tin left of the spools: the red and the blue one", "left", "button_tin",
         ["spool_blue", "spool_red"]),
        ("put the red spool next to the thimble and the white one", "close_to", "spool_red",
         ["spool_white", "thimble"]),
    ],
)  # fmt: skip
def test_what_a_comma_or_colon_spells_out_and_one_of_an_earlier_name(
    parser, spools, command, relation, target, refs
):
    assert ground(parser, spools, command)[:3] == (relation, target, refs)


def test_a_head_noun_inside_a_phrase_said_exactly_stays_a_relation_word(parser, tmp_path):
    objects = [
        table(),
        box("spinning_top", 0.3, 0.4, size=(0.06, 0.06, 0.06), name="spinning top"),
        box("rattle", -0.3, 0.4),
        box("picture_book", 0.0, 0.7, size=(0.24, 0.22, 0.02), name="picture book"),
    ]
    scene = load_scene(write_json(tmp_path / "s.json", {"objects": objects}))
    assert ground(parser, scene, "put the rattle on top of the picture book")[:3] == (
        "on_top", "rattle", ["picture_book"])  # fmt: skip


def test_a_whole_word_is_no_clipped_name_word(parser, tmp_path):
    objects = [table(), box("bookend", 0.3, 0.4, name="bookend"), box("mug", -0.3, 0.4)]
    scene = load_scene(write_json(tmp_path / "s.json", {"objects": objects}))
    with pytest.raises(InputError, match="no object matches 'book'"):
        ground(parser, scene, "put the mug next to the book")
