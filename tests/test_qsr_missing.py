"""`sceneman qsr --missing skip|carry`: JSONL traces whose objects come and go (occlusions)."""

import json

from tests.conftest import box, table


def _trace(*states) -> str:
    return "".join(json.dumps({"objects": [table(), *objects]}) + "\n" for objects in states)


# The tea is occluded in state 2 and the spoon only appears in state 3, beside the mug.
TRACE = _trace(
    [box("mug", 0.1, 0.5), box("tea", 0.4, 0.5)],
    [box("mug", 0.38, 0.5)],
    [box("mug", 0.1, 0.5), box("tea", 0.4, 0.5), box("spoon", 0.13, 0.5)],
)


def _relations(cli, mode: str) -> dict:
    result = cli("qsr", "-", "-c", "rcc8", "--missing", mode, input=TRACE)
    assert result.exit_code == 0, result.stderr
    lines = [json.loads(line) for line in result.stdout.splitlines()]
    return {(r["t"], *r["objects"]): r["relation"] for r in lines}


def test_skip_gives_no_relation_for_an_absent_object(cli):
    relations = _relations(cli, "skip")
    assert relations[1, "mug", "tea"] == "dc" and relations[3, "mug", "tea"] == "dc"
    assert relations[2, "mug", "table"] == "ntpp"  # the objects that are there still relate
    assert not any(t == 2 and "tea" in objects for t, *objects in relations)
    assert not any(t < 3 and "spoon" in objects for t, *objects in relations)
    assert relations[3, "mug", "spoon"] == "po"
    # every relation that exists: 3 objects (6 pairs) at t = 1, 2 (2) at t = 2, 4 (12) at t = 3
    assert len(relations) == 6 + 2 + 12


def test_carry_keeps_an_absent_object_where_it_was_last_seen(cli):
    relations = _relations(cli, "carry")
    assert relations[2, "mug", "tea"] == "po"  # the moved mug now overlaps the tea left at 0.4
    assert not any(t < 3 and "spoon" in objects for t, *objects in relations)  # not seen yet
    assert len(relations) == 6 + 6 + 12


def test_refuse_is_the_default_and_names_the_option(cli):
    result = cli("qsr", "-", "-c", "rcc8", input=TRACE)
    assert result.exit_code == 2
    assert "line 2: lacks object 'tea'" in result.stderr and "--missing" in result.stderr
    result = cli("qsr", "-", "-c", "rcc8", "--missing", "guess", input=TRACE)
    assert result.exit_code == 2
    assert "'--missing': 'guess' is not one of 'refuse', 'skip', 'carry'." in result.stderr


def test_tsv_output_leaves_out_the_same_relations(cli):
    result = cli("qsr", "-", "-c", "rcc8", "--missing", "skip", "--format", "tsv", input=TRACE)
    rows = result.stdout.splitlines()
    assert rows[0] == "t\tobjects\trelation" and len(rows) == 1 + 6 + 2 + 12
    assert "2\tmug tea\tdc" not in rows and "2\tmug table\tntpp" in rows
