"""Fit one cylindrical distribution per relation from demonstrations (eq. 23-26)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from sceneman_cli.relations.catalog import RELATIONS
from sceneman_cli.relations.cylindrical import DEFAULT_KAPPA_MAX, DEFAULT_MIN_STD, CylindricalDistribution
from sceneman_cli.relations.frames import RelationFrame
from sceneman_cli.relations.modelfile import RelationModels
from sceneman_cli.scene.geometry import AABB


def demonstration_coordinates(relation: str, reference_aabb, target_before, target_after) -> np.ndarray:
    """The demonstrated target position in the relation's cylindrical coordinates (eq. 24)."""
    box = AABB(np.asarray(reference_aabb[0], dtype=float), np.asarray(reference_aabb[1], dtype=float))
    frame = RelationFrame.build(RELATIONS[relation].type, box, np.asarray(target_before, dtype=float))
    return frame.to_cylindrical(np.asarray(target_after, dtype=float))[0]


def fit_relations(
    records: Sequence,
    provenance: dict,
    min_std: float = DEFAULT_MIN_STD,
    kappa_max: float = DEFAULT_KAPPA_MAX,
    on_relation: Callable[[str], None] | None = None,
) -> RelationModels:
    """Group demonstrations by relation and fit each group; ``on_relation`` reports progress."""
    from sceneman_cli.errors import InputError

    grouped: dict[str, list[np.ndarray]] = {}
    for record in records:
        g = record.geometry
        try:
            coords = demonstration_coordinates(
                record.relation, g.reference_aabb, g.target_bottom_before, g.target_bottom_after
            )
        except InputError as exc:
            where = record.source.get("after", record.id)
            raise InputError(f"demonstration {record.id} ({where}): {exc.problems[0]}") from None
        grouped.setdefault(record.relation, []).append(coords)
    distributions = {}
    for relation in [rid for rid in RELATIONS if rid in grouped]:
        distributions[relation] = CylindricalDistribution(min_std=min_std, kappa_max=kappa_max).fit(
            np.array(grouped[relation])
        )
        if on_relation:
            on_relation(relation)
    return RelationModels(distributions, provenance)
