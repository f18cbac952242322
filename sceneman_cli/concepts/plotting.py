"""The map of learned concepts (like the paper's Fig. 5): each concept's position Gaussian as a 2-sigma
ellipse with an arrow for its heading, its steps, its place words and objects, and the sampler's trace."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sceneman_cli.concepts.limits import MAX_COORDINATE
from sceneman_cli.concepts.model import SpatialConcepts
from sceneman_cli.errors import InputError
from sceneman_cli.plotting import pyplot, save_png

# A ROS map of 10 km x 10 km at 5 cm a pixel is 4e10 pixels; real ones are a few million (EMLab's 0.3
# million). The image is decoded only when its header declares at most this many pixels.
MAX_MAP_PIXELS = 50_000_000


def read_map_yaml(path: Path) -> tuple[Path, float, float, float]:
    """(image path, resolution in m/pixel, origin x, origin y) of a ROS map YAML."""
    from sceneman_cli.fileio import load_yaml

    meta = load_yaml(path)
    expected = f"{path}: expected a ROS map YAML with image, resolution and origin"
    if not (isinstance(meta, dict) and isinstance(meta.get("image"), str) and meta["image"].strip()):
        raise InputError(expected)
    try:
        resolution = float(meta["resolution"])
        origin_x, origin_y = float(meta["origin"][0]), float(meta["origin"][1])
    except (TypeError, KeyError, ValueError, IndexError, OverflowError):
        raise InputError(expected) from None
    if not (math.isfinite(resolution) and resolution > 0):
        raise InputError(f"{path}: resolution must be a finite number > 0 (m per pixel; got {resolution})")
    if not (math.isfinite(origin_x) and math.isfinite(origin_y)):
        raise InputError(f"{path}: origin must be finite numbers (got {origin_x}, {origin_y})")
    return (Path(path).parent / meta["image"]).resolve(), resolution, origin_x, origin_y


def read_occupancy_map(path: Path) -> tuple[np.ndarray, list[float]]:
    """A ROS map (``.yaml`` naming a ``.pgm``/``.png``) as an image and its extent in metres."""
    from PIL import Image

    from sceneman_cli.fileio import MAX_INPUT_BYTES, regular_file

    image_path, resolution, origin_x, origin_y = read_map_yaml(path)
    regular_file(image_path, MAX_INPUT_BYTES)
    pil_cap, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, None  # ours, below, is tighter and says more
    try:
        with Image.open(image_path) as picture:  # reads the header only
            width, height = picture.size
            if width * height > MAX_MAP_PIXELS:
                raise InputError(
                    f"{image_path}: the map image declares {width} x {height} pixels, more than the cap "
                    f"of {MAX_MAP_PIXELS:,}"
                )
            image = np.asarray(picture.convert("L"))
    except (OSError, ValueError, SyntaxError) as exc:
        raise InputError(f"{image_path}: cannot read the map image ({exc})") from None
    finally:
        Image.MAX_IMAGE_PIXELS = pil_cap
    extent = [origin_x, origin_x + width * resolution, origin_y, origin_y + height * resolution]
    if not all(abs(v) <= MAX_COORDINATE for v in extent):  # also catches an overflow to infinity
        raise InputError(
            f"{path}: the map spans {extent[0]:g}..{extent[1]:g} x {extent[2]:g}..{extent[3]:g} m; "
            f"it must lie within ±{MAX_COORDINATE:g} m, as positions do (check resolution and origin)"
        )
    return image, extent


def plot_concepts(
    model: SpatialConcepts,
    path: Path,
    positions: np.ndarray | None = None,
    assignments: np.ndarray | None = None,
    occupancy: Path | None = None,
    top: int = 10,
    title: str | None = None,
) -> None:
    from matplotlib.patches import Ellipse

    plt = pyplot()

    order = np.argsort(-model.counts_, kind="stable")[:top]
    colours = plt.get_cmap("tab10" if len(order) <= 10 else "tab20")(np.linspace(0, 1, max(len(order), 1)))
    fig = plt.figure(figsize=(16, 9), layout="constrained")
    grid = fig.add_gridspec(max(len(order), 1) // 2 + 2, 4, width_ratios=[3, 3, 1.6, 1.6])
    ax = fig.add_subplot(grid[:-1, :2])
    if occupancy is not None:
        image, extent = read_occupancy_map(occupancy)
        ax.imshow(image, cmap="gray", extent=extent, origin="upper", alpha=0.6, zorder=0)
    if positions is not None:
        ax.scatter(positions[:, 0], positions[:, 1], s=2, c="#bbbbbb", zorder=1)
        if assignments is not None:
            for rank, k in enumerate(order):
                mine = assignments == k
                ax.scatter(positions[mine, 0], positions[mine, 1], s=3, color=colours[rank], zorder=2)
    for rank, k in enumerate(order):
        mean, cov = model.means_[k], model.covariances_[k][:2, :2]
        values, vectors = np.linalg.eigh(cov)
        angle = math.degrees(math.atan2(vectors[1, 1], vectors[0, 1]))
        width, height = 4 * np.sqrt(values[1]), 4 * np.sqrt(values[0])
        ax.add_patch(Ellipse(mean[:2], width, height, angle=angle, color=colours[rank], alpha=0.3, zorder=3))
        theta = math.atan2(mean[2], mean[3])
        length = 0.6 * max(math.hypot(mean[2], mean[3]), 0.2)
        ax.annotate("", xy=(mean[0] + length * math.cos(theta), mean[1] + length * math.sin(theta)),
                    xytext=(mean[0], mean[1]), zorder=4,
                    arrowprops={"arrowstyle": "-|>", "color": colours[rank], "lw": 2})  # fmt: skip
        ax.text(mean[0], mean[1], str(k), fontsize=9, ha="center", va="center", zorder=5, weight="bold")
    if positions is not None:
        pad = 1.0
        ax.set_xlim(positions[:, 0].min() - pad, positions[:, 0].max() + pad)
        ax.set_ylim(positions[:, 1].min() - pad, positions[:, 1].max() + pad)
    else:
        ax.autoscale_view()
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or f"{len(model.weights_)} concepts ({len(order)} largest drawn, 2-sigma ellipses)")

    trace = fig.add_subplot(grid[-1, :2])
    trace.plot(np.arange(1, len(model.log_joint_) + 1), model.log_joint_, color="#333333")
    trace.set_xlabel("Gibbs sweep")
    trace.set_ylabel("log joint")

    for rank, k in enumerate(order):
        cell = fig.add_subplot(grid[rank // 2, 2 + rank % 2])
        names, values = _histogram(model, k)
        cell.barh(range(len(names)), values, color=colours[rank])
        cell.set_yticks(range(len(names)), names, fontsize=7)
        cell.invert_yaxis()
        cell.set_xlim(0, 1)
        cell.tick_params(axis="x", labelsize=6)
        cell.set_title(f"concept {k} ({model.counts_[k]} steps)", fontsize=8, color=colours[rank])
    save_png(fig, path, dpi=130, tight=True)


def _histogram(model: SpatialConcepts, k: int, n_words: int = 3, n_objects: int = 3):
    """The concept's most probable utterances (p(phrase | k)) and objects (phi_k)."""
    names, values = [], []
    if model.phrases_ and model.word_totals_[k] == 0:
        names.append("(no words heard)")
        values.append(0.0)
    elif model.phrases_:
        probs = model.phrases_by_concept()[k]
        for i in np.argsort(-probs)[:n_words]:
            names.append(f'"{model.phrases_[i]}"'[:34])
            values.append(probs[i])
    if model.labels_:
        probs = model.object_probs_[k]
        for i in np.argsort(-probs)[:n_objects]:
            names.append(model.labels_[i][:34])
            values.append(probs[i])
    return names, values


def plot_log_scores(results: dict[str, list[dict]], models: list[str], path: str | Path) -> None:
    """ARI per labelled log: each model's median over the seeds as a bar, min to max as a line."""
    plt = pyplot()

    logs = list(results)
    width = 0.8 / len(models)
    figure, axes = plt.subplots(figsize=(max(6.0, 0.9 * len(logs)), 3.6))
    for m, name in enumerate(models):
        scores = np.array([[run[name]["ari"] for run in results[log]] for log in logs])
        centre = np.arange(len(logs)) + (m - (len(models) - 1) / 2) * width
        median = np.median(scores, axis=1)
        axes.bar(centre, median, width, label=name)
        axes.vlines(centre, scores.min(axis=1), scores.max(axis=1), color="black", linewidth=0.8)
    axes.set_xticks(np.arange(len(logs)), logs, rotation=30, ha="right")
    axes.set_ylabel("ARI against the true places")
    axes.set_ylim(-0.15, 1.05)
    axes.axhline(0, color="grey", linewidth=0.5)
    axes.legend(fontsize=8, ncol=len(models), loc="lower center", bbox_to_anchor=(0.5, 1.0))
    figure.tight_layout()
    save_png(figure, path, dpi=110)
