"""Where in the image the calibration board was seen: each view's board outline and points over the frame.

A calibration is determined where the board was seen; distortion far from every view is extrapolated.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sceneman_cli.plotting import pyplot, save_png


def plot_coverage(result, path: Path) -> None:
    """The image frame with each used view's board outline (convex hull) and points, one colour a view,
    and the views' reprojection errors in the legend."""
    import cv2
    from matplotlib.patches import Polygon

    plt = pyplot()
    width, height = result.camera.width, result.camera.height
    fig, ax = plt.subplots(figsize=(9, 9 * height / width + 1.0), layout="constrained")
    colours = plt.get_cmap("tab20")
    for k, (source, pixels) in enumerate(result.view_points.items()):
        colour = colours(k % 20)
        hull = cv2.convexHull(pixels.astype(np.float32)).reshape(-1, 2)
        ax.add_patch(Polygon(hull, closed=True, facecolor=(*colour[:3], 0.15), edgecolor=colour, lw=1.2))
        label = f"{Path(source).name}: {result.view_errors[source]:.2f} px"
        ax.plot(pixels[:, 0], pixels[:, 1], ".", ms=2.5, color=colour, label=label)
    ax.add_patch(plt.Rectangle((0, 0), width, height, fill=False, edgecolor="black", lw=1.5))
    ax.set_xlim(-0.02 * width, 1.02 * width)
    ax.set_ylim(1.02 * height, -0.02 * height)  # image rows grow downwards
    ax.set_aspect("equal")
    ax.set_xlabel("x (px)")
    ax.set_ylabel("y (px)")
    ax.set_title(
        f"{len(result.view_points)} views, RMS {result.rms:.3f} px; the board covered "
        f"{100 * result.coverage():.0f} % of the image"
    )
    if len(result.view_points) <= 20:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, title="view: reprojection")
    save_png(fig, path, dpi=110)
