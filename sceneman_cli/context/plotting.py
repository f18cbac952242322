"""Figures like the paper's Fig. 2 (LOOF) and Fig. 3 (STF): accuracy against PA, min-max error bars."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sceneman_cli.context.experiment import FUSIONS, MODELS, PROTOCOLS
from sceneman_cli.plotting import pyplot, save_png

COLOURS = {"SM": "#d62728", "TDRC": "#1f77b4", "TDR": "#2ca02c", "TD": "#9467bd", "T": "#ff7f0e"}
TP_COLOURS = ["#17becf", "#bcbd22", "#8c564b", "#e377c2"]


def _summary(rows, protocol, model, tp):
    chosen = [r for r in rows if r["protocol"] == protocol and r["model"] == model and r["tp"] == tp]
    pas = sorted({r["pa"] for r in chosen})
    acc = [[r["accuracy"] for r in chosen if r["pa"] == pa] for pa in pas]
    raw = [np.mean([r["raw_accuracy"] for r in chosen if r["pa"] == pa]) for pa in pas]
    mean = np.array([np.mean(a) for a in acc])
    low = mean - np.array([min(a) for a in acc])
    high = np.array([max(a) for a in acc]) - mean
    return np.array(pas, dtype=float), mean, np.vstack([low, high]), np.array(raw)


def plot_results(rows: list[dict], path: Path) -> None:
    """Per protocol a row of panels for the first fusion in the rows (calibrated when run): all models at
    the TP nearest 60 %; with several TPs also all models at the smallest other TP (else the largest), SM
    and TDRC at every TP; with both fusions SM and TDR under the other. Raw perception: black dashes."""
    plt = pyplot()

    fusions = [f for f in FUSIONS if any(r["fusion"] == f for r in rows)]
    shown = [r for r in rows if r["fusion"] == fusions[0]]
    protocols = [p for p in PROTOCOLS if any(r["protocol"] == p for r in rows)]
    layouts = []
    for protocol in protocols:
        tps = sorted({r["tp"] for r in rows if r["protocol"] == protocol})
        main_tp = min(tps, key=lambda tp: abs(tp - 60))
        name = fusions[0]
        every_model = [(m, main_tp, COLOURS[m]) for m in MODELS]
        panels = [(f"{name}: all models, TP = {main_tp:g} %", shown, every_model)]
        if len(tps) > 1:
            per_tp = {m: [(m, tp, TP_COLOURS[k % 4]) for k, tp in enumerate(tps)] for m in ("SM", "TDRC")}
            other_tp = tps[0] if tps[0] != main_tp else tps[-1]
            other_models = [(m, other_tp, COLOURS[m]) for m in MODELS]
            panels += [
                (f"{name}: all models, TP = {other_tp:g} %", shown, other_models),
                (f"{name}: SM at each TP", shown, per_tp["SM"]),
                (f"{name}: TDRC at each TP", shown, per_tp["TDRC"]),
            ]
        for fusion in fusions[1:]:
            others = [r for r in rows if r["fusion"] == fusion]
            curves = [(m, main_tp, COLOURS[m]) for m in ("SM", "TDR")]
            panels.append((f"{fusion}: SM and TDR, TP = {main_tp:g} %", others, curves))
        layouts.append((protocol, panels))
    width = max(len(panels) for _, panels in layouts)
    fig, axes = plt.subplots(len(layouts), width, figsize=(4.3 * width, 4.2 * len(layouts)), squeeze=False)
    for row_axes, (protocol, panels) in zip(axes, layouts, strict=True):
        for ax in row_axes[len(panels) :]:
            ax.set_visible(False)
        for ax, (title, chosen, curves) in zip(row_axes, panels, strict=False):
            raw = None
            for k, (model, tp, colour) in enumerate(curves):
                pa, mean, err, raw = _summary(chosen, protocol, model, tp)
                label = model if "all models" in title or "and" in title else f"{model}, TP {tp:g} %"
                shift = (k - len(curves) / 2) * 0.6  # side by side, so the bars stay readable
                ax.errorbar(
                    pa + shift, mean, yerr=err, marker="o", ms=4, capsize=3, color=colour, label=label
                )
            if raw is not None:  # a dash marker keeps a single PA visible
                ax.plot(pa, raw, color="black", lw=1.2, ls="--", marker="_", ms=14, label="perception alone")
            ax.set(
                title=f"{protocol.upper()}, {title}", xlabel="PA (%)", ylabel="accuracy", xlim=(-3, 103),
                ylim=(-0.02, 1.02),
            )  # fmt: skip
            ax.title.set_fontsize(9)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    save_png(fig, path, dpi=110)


def plot_reliability(rows: list[dict], path: Path, bins: int = 10) -> None:
    """A reliability diagram per model: accuracy against the fused posterior's confidence in equal-width
    bins, pooled over protocols, TPs, PAs and folds; one curve per fusion, its ECE in the legend."""
    plt = pyplot()

    from sceneman_cli.context.fusion import expected_calibration_error

    models = [m for m in MODELS if any(r["model"] == m for r in rows)]
    fig, axes = plt.subplots(1, len(models), figsize=(3.4 * len(models), 3.6), squeeze=False)
    for ax, model in zip(axes[0], models, strict=True):
        for fusion, style in zip(FUSIONS, ("-", "--"), strict=True):
            chosen = [r for r in rows if r["model"] == model and r["fusion"] == fusion]
            if not chosen:
                continue
            confidence = np.concatenate([r["_confidence"] for r in chosen])
            correct = np.concatenate([r["_correct"] for r in chosen])
            which = np.minimum((confidence * bins).astype(int), bins - 1)
            filled = [b for b in range(bins) if (which == b).any()]
            x = [confidence[which == b].mean() for b in filled]
            y = [correct[which == b].mean() for b in filled]
            ece = expected_calibration_error(confidence, correct, bins)
            ax.plot(x, y, style, marker="o", ms=4, color=COLOURS[model], label=f"{fusion} (ECE {ece:.3f})")
        ax.plot([0, 1], [0, 1], color="grey", lw=0.8)
        ax.set(title=model, xlabel="confidence of the label", ylabel="accuracy", xlim=(0, 1), ylim=(0, 1))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    save_png(fig, path, dpi=110)
