"""What a demonstration dataset holds: per-relation counts, references per demonstration, scenes, objects."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence


def dataset_summary(records: Sequence) -> dict:
    """A JSON-ready summary of validated :class:`~sceneman_cli.collection.dataset.Demonstration` records.

    ``relations`` maps each relation id to its number of demonstrations, the distribution of reference
    counts and its distinct targets; ``scenes`` counts the distinct initial scenes (the ``before`` file
    each demonstration came from); ``objects`` counts how often each object name takes part, as target or
    reference.
    """
    relations: dict[str, dict] = {}
    objects: Counter = Counter()
    scenes: set[str] = set()
    references: Counter = Counter()
    for record in records:
        entry = relations.setdefault(
            record.relation, {"demonstrations": 0, "references": Counter(), "targets": set()}
        )
        entry["demonstrations"] += 1
        entry["references"][len(record.references)] += 1
        entry["targets"].add(record.target)
        references[len(record.references)] += 1
        scenes.add(record.source.get("before", record.id))
        objects.update(obj.name for obj in record.before)
    return {
        "demonstrations": len(records),
        "scenes": len(scenes),
        "references_per_demonstration": {str(k): v for k, v in sorted(references.items())},
        "relations": {
            rid: {
                "demonstrations": entry["demonstrations"],
                "references": {str(k): v for k, v in sorted(entry["references"].items())},
                "targets": sorted(entry["targets"]),
            }
            for rid, entry in sorted(relations.items(), key=lambda item: _catalogue_order(item[0]))
        },
        "objects": dict(sorted(objects.items(), key=lambda item: (-item[1], item[0]))),
    }


def _catalogue_order(relation_id: str) -> tuple[int, str]:
    from sceneman_cli.relation_catalog import RELATIONS

    order = list(RELATIONS)
    return (order.index(relation_id) if relation_id in order else len(order), relation_id)
