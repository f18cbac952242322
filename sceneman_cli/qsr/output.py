"""Formatting QSR results: JSON lines, QSRlib-compatible TSV, or relation facts written into a scene."""

from __future__ import annotations

import json

import numpy as np

from sceneman_cli.qsr.base import QSRResult


def _interleave(
    n_steps: int, step_prefix: list[str], suffixes: list[np.ndarray], results: list[QSRResult]
) -> str:
    """Join ``step_prefix[t] + suffix`` for every step and every suffix of that step, in one pass.

    ``suffixes`` holds, per calculus, a ``(T, P)`` object array of already formatted line ends; nothing is
    concatenated per line: the pieces are laid out alternately and joined once.
    """
    ends = np.concatenate(suffixes, axis=1)
    pieces = np.empty((n_steps, ends.shape[1], 2), dtype=object)
    pieces[:, :, 0] = np.asarray(step_prefix, dtype=object)[:, None]
    pieces[:, :, 1] = ends
    if any(result.valid is not None for result in results):  # relations of absent objects are left out
        valid = np.concatenate(
            [r.valid if r.valid is not None else np.ones(r.codes.shape, dtype=bool) for r in results], axis=1
        )
        pieces[~valid] = ""
    return "".join(pieces.ravel().tolist())


def _line_ends(result: QSRResult, formatted_tuples: list[str], formatted_relations: list[str]) -> np.ndarray:
    """``formatted_tuples[k] + formatted_relations[code]`` for every (t, k), gathered from a small table.

    The table holds every (tuple, relation) when that is smaller than the output (long traces); otherwise
    only the pairs that occur: a state of 1,000 objects under ra's 169 relations would be 169 million.
    """
    n_relations = len(result.relations)
    keys = np.arange(len(formatted_tuples)) * n_relations + result.codes
    if len(formatted_tuples) * n_relations <= keys.size:
        table = np.asarray([m + r for m in formatted_tuples for r in formatted_relations], dtype=object)
        return table[keys]
    used, where = np.unique(keys, return_inverse=True)
    table = np.asarray(
        [formatted_tuples[k // n_relations] + formatted_relations[k % n_relations] for k in used.tolist()],
        dtype=object,
    )
    return table[where.reshape(keys.shape)]


def tsv_text(results: list[QSRResult]) -> str:
    """Header and rows ``t<TAB>objects<TAB>relation`` (a ``calculus`` column after objects when several).

    Rows go by time step, then calculus in the order given, then tuple in QSRlib's order; with one calculus
    the text is byte-for-byte QSRlib's conformance format.
    """
    several = len(results) > 1
    header = "t\tobjects\tcalculus\trelation\n" if several else "t\tobjects\trelation\n"
    if not results or not sum(result.codes.size for result in results):
        return header
    ends = []
    for result in results:
        middle = [
            "\t" + " ".join(names) + (f"\t{result.calculus}\t" if several else "\t")
            for names in result.tuple_names()
        ]
        ends.append(_line_ends(result, middle, [r + "\n" for r in result.relations]))
    n_steps = results[0].codes.shape[0]
    return header + _interleave(n_steps, [str(t) for t in range(1, n_steps + 1)], ends, results)


def jsonl_text(results: list[QSRResult]) -> str:
    """One JSON object per relation: ``{"t", "objects", "calculus", "relation"}``, in the TSV's order."""
    if not results or not sum(result.codes.size for result in results):
        return ""
    ends = []
    for result in results:
        middle = [
            f', "objects": {json.dumps(list(names))}, "calculus": {json.dumps(result.calculus)}, "relation": '
            for names in result.tuple_names()
        ]
        ends.append(_line_ends(result, middle, [json.dumps(r) + "}\n" for r in result.relations]))
    n_steps = results[0].codes.shape[0]
    return _interleave(n_steps, [f'{{"t": {t}' for t in range(1, n_steps + 1)], ends, results)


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
