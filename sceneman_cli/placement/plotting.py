"""The picture of a placement, as in the paper's Table I: top and side views of the scene, every feasible
candidate coloured by density, every rejected one marked by why, and the chosen position (none when
every candidate was rejected)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sceneman_cli.plotting import pyplot, save_png

COLOURS = {"target": "#2ca02c", "reference": "#e6b400", "furniture": "#d9d9d9", "other": "#8c9fb5"}
# one per rejection, in the order of feasibility.REJECTIONS: off furniture, unsupported, over the edge,
# centre of mass outside, collision, off level, improbable
REJECTION_PALETTE = ("#7f7f7f", "#9467bd", "#ff7f0e", "#e377c2", "#b22222", "#17becf", "#bcbd22")


def _outline(vertices: np.ndarray, axes: tuple[int, int]) -> np.ndarray:
    from scipy.spatial import ConvexHull, QhullError

    points = vertices[:, list(axes)]
    try:
        return points[ConvexHull(points).vertices]
    except QhullError:
        return points


def plot_placement(scene, placement, path: Path) -> None:
    """Top (x-y) and side (x-z) views: objects, candidates coloured by density, rejections, the choice."""
    from matplotlib.patches import Polygon

    from sceneman_cli.placement.feasibility import REJECTIONS, Verdict
    from sceneman_cli.relation_catalog import RELATIONS
    from sceneman_cli.scene.geometry import oriented_vertices

    plt = pyplot()
    cands = placement.candidates
    outlines = [oriented_vertices(scene, obj) + np.asarray(obj.position) for obj in scene.objects]
    every = np.vstack([*outlines, cands.settled[cands.status != "unchecked"]])
    low, high = every.min(axis=0) - 0.03, every.max(axis=0) + 0.03
    span = high - low
    fig, (top, side) = plt.subplots(
        2, 1, figsize=(9, 9 * (span[1] + span[2]) / span[0] + 1.2), layout="constrained",
        gridspec_kw={"height_ratios": [span[1], span[2]]},
    )  # fmt: skip
    views = ((top, (0, 1), "y (m, away from the agent)"), (side, (0, 2), "z (m)"))
    chosen = placement.position is not None
    shift = placement.position - np.asarray(scene.get(placement.target).position) if chosen else None
    for obj, vertices in zip(scene.objects, outlines, strict=True):
        role = (
            "target" if obj.id == placement.target
            else "reference" if obj.id in placement.references
            else "other" if obj.movable else "furniture"
        )  # fmt: skip
        for ax, axes, _ in views:
            ax.add_patch(
                Polygon(
                    _outline(vertices, axes),
                    closed=True,
                    fc=COLOURS[role],
                    ec="#444444",
                    lw=0.6,
                    alpha=0.9,
                    zorder=1 if role == "furniture" else 2,
                )
            )
            if axes == (0, 1) and role != "furniture":
                ax.annotate(
                    obj.name, vertices[:, :2].mean(axis=0), fontsize=7, ha="center", va="center", zorder=7
                )
            if role == "target" and chosen:
                ax.add_patch(
                    Polygon(
                        _outline(vertices + shift, axes),
                        closed=True,
                        fc=COLOURS["target"],
                        ec=COLOURS["target"],
                        lw=1.2,
                        ls="--",
                        alpha=0.35,
                        zorder=5,
                    )
                )
    status = cands.status
    density = np.exp(cands.log_density - cands.log_density.max())
    # densest last, so that they are drawn on top
    feasible = np.flatnonzero(status == Verdict.FEASIBLE.value)
    feasible = feasible[np.argsort(density[feasible])]
    for ax, axes, ylabel in views:
        for reason, colour in zip(REJECTIONS, REJECTION_PALETTE, strict=True):
            rejected = status == reason.value
            if rejected.any():
                ax.scatter(
                    cands.settled[rejected, axes[0]], cands.settled[rejected, axes[1]], marker="x", s=10,
                    c=colour, alpha=0.45, lw=0.7, zorder=3,
                    label=f"{reason.value.replace('_', ' ')} ({int(rejected.sum())})",
                )  # fmt: skip
        points = ax.scatter(
            cands.settled[feasible, axes[0]],
            cands.settled[feasible, axes[1]],
            c=density[feasible],
            cmap="viridis",
            vmin=0,
            vmax=1,
            s=12,
            zorder=4,
            label=f"feasible ({len(feasible)})",
        )
        if chosen:
            ax.scatter(
                *placement.position[list(axes)],
                marker="*",
                s=260,
                c="red",
                ec="black",
                zorder=6,
                label="chosen",
            )
        ax.set_ylabel(ylabel)
        ax.set_aspect("equal")
        ax.set_xlim(low[0], high[0])
        ax.set_ylim(low[axes[1]], high[axes[1]])
    side.set_xlabel("x (m, to the agent's right)")
    top.set_title("top view")
    side.set_title("side view, from the agent")
    top.legend(loc="upper left", fontsize=8, framealpha=0.8)
    fig.colorbar(points, ax=[top, side], shrink=0.6, label="density / max density")
    refs = " and ".join(scene.get(r).name for r in placement.references)
    phrase = RELATIONS[placement.relation].phrase
    failed = "" if chosen else ": no feasible placement"
    fig.suptitle(
        f"put the {scene.get(placement.target).name} {phrase} the {refs}  ({placement.relation}){failed}"
    )
    save_png(fig, path, dpi=130, tight=True)
