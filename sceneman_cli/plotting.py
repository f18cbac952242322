"""Pictures (matplotlib, Agg backend): placements as in the paper's Table I, distributions as in Fig. 3a."""

from __future__ import annotations

from pathlib import Path

import numpy as np

COLOURS = {"target": "#2ca02c", "reference": "#e6b400", "furniture": "#d9d9d9", "other": "#8c9fb5"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> None:
    import io

    from sceneman_cli.fileio import write_atomic_bytes

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=130, bbox_inches="tight")
    write_atomic_bytes(path, buffer.getvalue())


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

    from sceneman_cli.placement.feasibility import Verdict
    from sceneman_cli.relation_catalog import RELATIONS
    from sceneman_cli.scene.geometry import oriented_vertices

    plt = _pyplot()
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
    shift = placement.position - np.asarray(scene.get(placement.target).position)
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
            if role == "target":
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
    rejected = (status != Verdict.FEASIBLE.value) & (status != "unchecked")
    density = np.exp(cands.log_density - cands.log_density.max())
    # densest last, so that they are drawn on top
    feasible = np.flatnonzero(status == Verdict.FEASIBLE.value)
    feasible = feasible[np.argsort(density[feasible])]
    for ax, axes, ylabel in views:
        ax.scatter(
            cands.settled[rejected, axes[0]],
            cands.settled[rejected, axes[1]],
            marker="x",
            s=10,
            c="#b22222",
            alpha=0.35,
            lw=0.7,
            zorder=3,
            label=f"rejected ({int(rejected.sum())})",
        )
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
        ax.scatter(
            *placement.position[list(axes)], marker="*", s=260, c="red", ec="black", zorder=6, label="chosen"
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
    fig.suptitle(f"put the {scene.get(placement.target).name} {phrase} the {refs}  ({placement.relation})")
    _save(fig, path)
    plt.close(fig)


def plot_models(
    models, path: Path, samples: int = 400, seed: int = 0, demonstrations: dict | None = None
) -> None:
    """One panel per relation: samples in the relation's (x, y) frame, coloured by height h.

    ``demonstrations`` maps relation ids to (n, 3) arrays of demonstrated (r, phi, h), drawn as crosses;
    each panel's axes are scaled to what it shows.
    """
    from matplotlib.patches import Rectangle

    from sceneman_cli.relations.frames import FrameKind, cartesian

    plt = _pyplot()
    relations = list(models.distributions)
    cols = 4
    rows = max(1, -(-len(relations) // cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, 3.4 * rows), squeeze=False)
    rng = np.random.default_rng(seed)
    for ax, rid in zip(axes.flat, relations, strict=False):
        dist = models.distributions[rid]
        points = cartesian(dist.sample(samples, rng))
        sc = ax.scatter(points[:, 0], points[:, 1], c=points[:, 2], cmap="coolwarm", s=6, vmin=-0.5, vmax=1.5)
        shown = points
        demos = (demonstrations or {}).get(rid)
        if demos is not None and len(demos):
            demo_points = cartesian(np.asarray(demos))
            ax.scatter(demo_points[:, 0], demo_points[:, 1], marker="x", s=28, c="black", lw=1.2, zorder=5,
                       label=f"{len(demo_points)} demonstrations")  # fmt: skip
            ax.legend(loc="lower right", fontsize=7, framealpha=0.8)
            shown = np.vstack([points, demo_points])
        frame = models.frame(rid)
        if frame is FrameKind.REFERENCE:
            ax.add_patch(Rectangle((-1, -1), 2, 2, fc="#e6b400", alpha=0.5, ec="black", lw=0.6))
        elif frame is FrameKind.SIZE_AWARE:  # r = 1: the two objects touch
            ax.add_patch(plt.Circle((0, 0), 1.0, fc="#e6b400", alpha=0.5, ec="black", lw=0.6))
        elif frame is FrameKind.METRIC:
            ax.add_patch(Rectangle((-0.05, -0.05), 0.1, 0.1, fc="#e6b400", alpha=0.5, ec="black", lw=0.6))
        else:
            ax.add_patch(Rectangle((-0.08, -0.08), 0.16, 0.16, fc="#e6b400", ec="black", lw=0.6))
            ax.scatter([1.0], [0.0], marker="o", s=50, c="#2ca02c", ec="black", zorder=3)
        ax.set_title(f"{rid} ({frame.value}, n={dist.n_samples_})", fontsize=9)
        ax.set_aspect("equal")
        floor = 0.2 if frame is FrameKind.METRIC else 1.6
        lim = max(floor, float(np.abs(shown[:, :2]).max()) * 1.05)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.axhline(0, color="#bbbbbb", lw=0.5)
        ax.axvline(0, color="#bbbbbb", lw=0.5)
    for ax in list(axes.flat)[len(relations) :]:
        ax.axis("off")
    fig.colorbar(sc, ax=axes, shrink=0.6, label="h (relation units)")
    fig.suptitle(
        "fitted relations: samples in each relation's frame (reference: reference box = yellow square; "
        "size-aware: touching = yellow disc; metric: metres, a 10 cm square; dynamic: initial target = "
        "green dot)",
        fontsize=10,
    )
    _save(fig, path)
    plt.close(fig)


__all__ = ["plot_models", "plot_placement"]
