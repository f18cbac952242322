"""The picture of fitted relations, as in the paper's Fig. 3a: samples of each relation's distribution in
its frame, with the demonstrations it was fitted to."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sceneman_cli.plotting import pyplot, save_png


def plot_models(
    models, path: Path, samples: int = 400, seed: int = 0, demonstrations: dict | None = None
) -> None:
    """One panel per relation: samples in the relation's (x, y) frame, coloured by height h.

    ``demonstrations`` maps relation ids to (n, 3) arrays of demonstrated (r, phi, h), drawn as crosses;
    each panel's axes are scaled to what it shows.
    """
    from matplotlib.patches import Rectangle

    from sceneman_cli.relations.frames import FrameKind, cartesian

    plt = pyplot()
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
    save_png(fig, path, dpi=130, tight=True)
