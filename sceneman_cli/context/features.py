"""Features of the metric model (Sec. 5.1) and the qualitative predicates of the QSR model (Sec. 5.2)."""

from __future__ import annotations

import numpy as np

from sceneman_cli.context.desks import Desk

SOF_NAMES = ("length_x", "length_y", "length_z", "centroid_x", "centroid_y", "centroid_z", "bearing")
OPF_NAMES = ("distance_3d", "distance_xy", "bearing", "log_volume_ratio", "vertical_displacement")

# Where the viewer (the robot) stands for the directional predicates: this far in front of the middle of the
# desk's front edge (the desk frame's origin is its front-left corner, +y into the desk).
VIEWER_DISTANCE = 0.5

# Predicate families: each ordered pair (A, B), "A relative to landmark B", takes exactly one value of each.
# A binary predicate's family is {holds, not}, so its absence is evidence too (the paper counts holding ones).
FAMILIES: dict[str, tuple[str, ...]] = {
    "direction": ("left", "right", "in_front", "behind", "same"),  # T: TPCC(viewer, B, A)
    "distance": ("very_close", "close", "distant"),  # D: learned boundaries on the xy distance
    "shorter": ("yes", "no"),  # R: A's z extent < B's
    "narrower": ("yes", "no"),  # R: A's x extent < B's
    "thinner": ("yes", "no"),  # R: A's y extent < B's
    "x_overlap": ("yes", "no"),  # C: Allen on the x projections: the intervals share more than a point
    "y_overlap": ("yes", "no"),  # C: the same on y
}
# The paper's combinations: ternary point (T), distance (D), relative size (R), projective connectivity (C).
COMBINATIONS: dict[str, tuple[str, ...]] = {
    "T": ("direction",),
    "TD": ("direction", "distance"),
    "TDR": ("direction", "distance", "shorter", "narrower", "thinner"),
    "TDRC": tuple(FAMILIES),
}
# TPCC's sector (last two letters) to the four directional predicates: 90-degree quadrants around the
# viewer->landmark axis ("back" = beyond the landmark as seen by the viewer).
_DIRECTION_OF_TPCC = {
    "lb": "behind", "rb": "behind", "sb": "behind",
    "bl": "left", "fl": "left", "sl": "left",
    "lf": "in_front", "rf": "in_front", "sf": "in_front",
    "fr": "right", "br": "right", "sr": "right",
}  # fmt: skip


def object_features(desk: Desk) -> np.ndarray:
    """SOF (n, 7): projected lengths on x, y, z; centroid; bearing of the centroid from the desk's corner."""
    bearing = np.arctan2(desk.centre[:, 1], desk.centre[:, 0])
    return np.column_stack([desk.extent, desk.centre, bearing])


def pair_features(desk: Desk) -> np.ndarray:
    """OPF (n, n, 5) for the ordered pair (i, j): 3D and xy centroid distance, bearing i->j,
    log volume ratio log(V_i / V_j) (the ratio's logarithm, so a mixture can model it), z_j - z_i."""
    delta = desk.centre[None, :, :] - desk.centre[:, None, :]  # delta[i, j] = c_j - c_i
    volume = np.prod(desk.extent, axis=1)
    log_ratio = np.log(volume[:, None] / volume[None, :])
    return np.stack(
        [
            np.linalg.norm(delta, axis=2),
            np.linalg.norm(delta[..., :2], axis=2),
            np.arctan2(delta[..., 1], delta[..., 0]),
            log_ratio,
            delta[..., 2],
        ],
        axis=2,
    )


def xy_distances(desk: Desk) -> np.ndarray:
    delta = desk.centre[None, :, :2] - desk.centre[:, None, :2]
    return np.linalg.norm(delta, axis=2)


def viewer_position(desk: Desk) -> tuple[float, float]:
    width = desk.table_size[0] if desk.table_size else float(np.mean(desk.centre[:, 0])) * 2
    return width / 2, -VIEWER_DISTANCE


def predicate_values(desk: Desk, distance_boundaries: np.ndarray) -> dict[str, np.ndarray]:
    """For each family, ``(n, n)`` value indices into FAMILIES[family] for the ordered pair (A=row, B=column).

    The diagonal is meaningless (no object is related to itself) and is never read.
    """
    from sceneman_cli.qsr import Trace, get_calculus
    from sceneman_cli.qsr.ra import ALLEN, allen

    n = desk.n_objects
    vx, vy = viewer_position(desk)
    x = np.concatenate([desk.centre[:, 0], [vx]])[None]
    y = np.concatenate([desk.centre[:, 1], [vy]])[None]
    pairs = np.array([(a, b) for a in range(n) for b in range(n) if a != b], dtype=np.intp).reshape(-1, 2)
    values: dict[str, np.ndarray] = {f: np.zeros((n, n), dtype=np.intp) for f in FAMILIES}
    if len(pairs) == 0:
        return values
    a, b = pairs[:, 0], pairs[:, 1]
    tpcc = get_calculus("tpcc")
    triples = np.column_stack([np.full(len(pairs), n), b, a])  # origin viewer, relatum B, referent A
    codes = tpcc.compute(Trace(tuple(range(n + 1)), x, y), triples)[0]
    direction_names = FAMILIES["direction"]
    to_direction = np.array(
        [direction_names.index(_DIRECTION_OF_TPCC.get(r[1:], "same")) for r in tpcc.relations], dtype=np.intp
    )
    values["direction"][a, b] = to_direction[codes]
    values["distance"][a, b] = np.searchsorted(distance_boundaries, xy_distances(desk)[a, b], side="right")
    for family, axis in (("shorter", 2), ("narrower", 0), ("thinner", 1)):
        values[family][a, b] = np.where(desk.extent[a, axis] < desk.extent[b, axis], 0, 1)
    low, high = desk.centre - desk.extent / 2, desk.centre + desk.extent / 2
    apart = {ALLEN.index(r) for r in ("<", ">", "m", "mi")}
    for family, axis in (("x_overlap", 0), ("y_overlap", 1)):
        relation = allen(low[a, axis], high[a, axis], low[b, axis], high[b, axis])
        values[family][a, b] = np.where(np.isin(relation, list(apart)), 1, 0)
    return values


def learn_distance_boundaries(distances: np.ndarray, random_state: int | None) -> np.ndarray:
    """Two boundaries between very-close / close / distant: 1-D k-means (k = 3) on observed pair
    distances; each boundary is the midpoint between neighbouring cluster centres."""
    import warnings

    from sklearn.cluster import KMeans
    from sklearn.exceptions import ConvergenceWarning
    from threadpoolctl import threadpool_limits

    distances = np.asarray(distances, dtype=float).reshape(-1, 1)
    if len(distances) == 0:
        return np.array([0.1, 0.3])
    terciles = np.quantile(distances, [1 / 3, 2 / 3])
    if len(np.unique(distances)) < 3:
        return terciles  # too few distinct distances to cluster: split at the terciles
    # Distances distinct as floats may still be one point to k-means (0 and 1e-300): it then finds fewer
    # than 3 clusters and says so in a warning; the terciles are the answer then too.
    with threadpool_limits(1), warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)
        try:
            kmeans = KMeans(n_clusters=3, n_init=10, random_state=random_state).fit(distances)
        except ConvergenceWarning:
            return terciles
    centres = np.sort(kmeans.cluster_centers_.ravel())
    return (centres[:-1] + centres[1:]) / 2
