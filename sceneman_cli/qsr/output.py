"""Formatting QSR results: JSON lines, QSRlib-compatible TSV, or relation facts written into a scene."""

from __future__ import annotations

import json

import numpy as np

from sceneman_cli.qsr.base import QSRResult

_LINES_PER_PIECE = 20_000  # lines formatted at a time: the output is written in pieces of about 0.6 MB


def _interleave(step_prefix: list[bytes], line_ends: list[tuple[list[bytes], np.ndarray]], results):
    """``step_prefix[t] + end`` for every step t and every line end of that step, in pieces of about
    ``_LINES_PER_PIECE`` lines.

    ``line_ends`` holds, per calculus, a table of formatted line ends and the ``(T, P)`` indices into it.
    Nothing is concatenated per line: a step's lines are its prefix joined between an empty first item and
    its line ends (``prefix.join([b"", end, end, ...])``), gathered from the tables in one numpy call.
    """
    tables, keys = [b""], []
    for table, indices in line_ends:
        keys.append(indices + len(tables))
        tables += table
    table = np.asarray(tables, dtype=object)
    index = np.concatenate([np.zeros((len(keys[0]), 1), dtype=keys[0].dtype), *keys], axis=1)
    absent = None
    if any(result.valid is not None for result in results):  # relations of absent objects are left out
        absent = ~np.concatenate(
            [r.valid if r.valid is not None else np.ones(r.codes.shape, dtype=bool) for r in results], axis=1
        )
    steps = max(1, _LINES_PER_PIECE // index.shape[1])
    for start in range(0, len(index), steps):
        rows = table[index[start : start + steps]].tolist()
        if absent is not None:
            for k in np.flatnonzero(absent[start : start + steps].any(axis=1)).tolist():
                gone = absent[start + k].tolist()
                rows[k] = [b""] + [
                    end for end, left_out in zip(rows[k][1:], gone, strict=True) if not left_out
                ]
        prefixes = step_prefix[start : start + steps]
        yield b"".join([prefix.join(row) for prefix, row in zip(prefixes, rows, strict=True)])


def _line_ends(
    result: QSRResult, formatted_tuples: list[str], formatted_relations: list[str]
) -> tuple[list[bytes], np.ndarray]:
    """A table of ``formatted_tuples[k] + formatted_relations[code]`` and the ``(T, P)`` index of every
    (t, k) into it.

    The table holds every (tuple, relation) when that is smaller than the output (long traces); otherwise
    only the pairs that occur: a state of 1,000 objects under ra's 169 relations would be 169 million.
    """
    n_relations = len(result.relations)
    keys = np.arange(len(formatted_tuples)) * n_relations + result.codes
    if len(formatted_tuples) * n_relations <= keys.size:
        table = [(m + r).encode() for m in formatted_tuples for r in formatted_relations]
        return table, keys
    used, where = np.unique(keys, return_inverse=True)
    table = [
        (formatted_tuples[k // n_relations] + formatted_relations[k % n_relations]).encode()
        for k in used.tolist()
    ]
    return table, where.reshape(keys.shape)


def tsv_pieces(results: list[QSRResult]):
    """The TSV as UTF-8 pieces: a header, then rows ``t<TAB>objects<TAB>relation`` (a ``calculus`` column
    after objects when several).

    Rows go by time step, then calculus in the order given, then tuple in QSRlib's order; with one calculus
    the text is byte-for-byte QSRlib's conformance format.
    """
    several = len(results) > 1
    yield b"t\tobjects\tcalculus\trelation\n" if several else b"t\tobjects\trelation\n"
    if not results or not sum(result.codes.size for result in results):
        return
    ends = []
    for result in results:
        middle = [
            "\t" + " ".join(names) + (f"\t{result.calculus}\t" if several else "\t")
            for names in result.tuple_names()
        ]
        ends.append(_line_ends(result, middle, [r + "\n" for r in result.relations]))
    n_steps = results[0].codes.shape[0]
    yield from _interleave([b"%d" % t for t in range(1, n_steps + 1)], ends, results)


def jsonl_pieces(results: list[QSRResult]):
    """One JSON object per relation, ``{"t", "objects", "calculus", "relation"}`` in the TSV's order, as
    UTF-8 pieces."""
    if not results or not sum(result.codes.size for result in results):
        return
    ends = []
    for result in results:
        middle = [
            f', "objects": {json.dumps(list(names))}, "calculus": {json.dumps(result.calculus)}, "relation": '
            for names in result.tuple_names()
        ]
        ends.append(_line_ends(result, middle, [json.dumps(r) + "}\n" for r in result.relations]))
    n_steps = results[0].codes.shape[0]
    yield from _interleave([b'{"t": %d' % t for t in range(1, n_steps + 1)], ends, results)


def relation_facts(results: list[QSRResult]) -> list[dict]:
    """The relations of a one-state result as scene relation facts.

    Dyadic ``o1 o2`` ("o1 relative to o2") becomes subject o1, references [o2]; triadic ``A B C`` (origin,
    relatum, referent) becomes subject C, references [A, B].
    """
    facts = []
    for result in results:
        labels = result.labels()[0]
        for names, label in zip(result.tuple_names(), labels, strict=True):
            subject, references = (names[0], names[1:]) if len(names) == 2 else (names[-1], names[:-1])
            facts.append(
                {
                    "calculus": result.calculus,
                    "relation": label,
                    "subject": subject,
                    "references": list(references),
                }
            )
    return facts
