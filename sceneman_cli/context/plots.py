"""Figures like the paper's Fig. 2 (LOOF) and Fig. 3 (STF): accuracy against PA, min-max error bars."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from sceneman_cli.context.experiment import MODELS, PROTOCOLS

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
    """Per protocol a row of panels: all models at the TP nearest 60 %, all models at the smallest TP,
    SM at every TP, TDRC at every TP; raw perception as a black line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sceneman_cli.fileio import write_atomic_bytes

    protocols = [p for p in PROTOCOLS if any(r["protocol"] == p for r in rows)]
    fig, axes = plt.subplots(len(protocols), 4, figsize=(17, 4.2 * len(protocols)), squeeze=False)
    for row_axes, protocol in zip(axes, protocols, strict=True):
        tps = sorted({r["tp"] for r in rows if r["protocol"] == protocol})
        main_tp = min(tps, key=lambda tp: abs(tp - 60))
        panels = [
            (f"all models, TP = {main_tp:g} %", [(m, main_tp, COLOURS[m]) for m in MODELS]),
            (f"all models, TP = {tps[0]:g} %", [(m, tps[0], COLOURS[m]) for m in MODELS]),
            ("SM at each TP", [("SM", tp, TP_COLOURS[k % 4]) for k, tp in enumerate(tps)]),
            ("TDRC at each TP", [("TDRC", tp, TP_COLOURS[k % 4]) for k, tp in enumerate(tps)]),
        ]
        for ax, (title, curves) in zip(row_axes, panels, strict=True):
            raw = None
            for k, (model, tp, colour) in enumerate(curves):
                pa, mean, err, raw = _summary(rows, protocol, model, tp)
                label = model if title.startswith("all") else f"{model}, TP {tp:g} %"
                shift = (k - len(curves) / 2) * 0.6  # side by side, so the bars stay readable
                ax.errorbar(
                    pa + shift, mean, yerr=err, marker="o", ms=4, capsize=3, color=colour, label=label
                )
            if raw is not None:  # a dash marker keeps a single PA visible
                ax.plot(pa, raw, color="black", lw=1.2, ls="--", marker="_", ms=14, label="perception alone")
                ax.set_xlim(float(min(pa)) - 5, float(max(pa)) + 5)  # in PA units, whatever the grid
            ax.set(
                title=f"{protocol.upper()}: {title}", xlabel="PA (%)", ylabel="accuracy", ylim=(-0.02, 1.02)
            )
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    write_atomic_bytes(path, buffer.getvalue())
