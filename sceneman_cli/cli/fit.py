"""`sceneman fit`: fit one cylindrical distribution per relation and write them as YAML."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import app, progress, reports_errors, stderr_console
from sceneman_cli.cli.options import Json, Output, Plot, Quiet


@app.command("fit")
@reports_errors
def fit_cli(
    dataset: Path = typer.Argument(..., help="JSONL dataset written by `sceneman ingest` ('-' for stdin)."),
    output: Output("YAML model file to write ('-' for stdout).") = ...,
    min_std: float = typer.Option(0.02, help="Floor on the (r, h) standard deviations, in relation units."),
    kappa_max: float = typer.Option(100.0, help="Cap on the von Mises concentration."),
    frame: list[str] | None = typer.Option(
        None,
        "--frame",
        metavar="FRAME",
        help="Fit in this frame instead of choosing by leave-one-out: FRAME for every static relation, or "
        "RELATION=FRAME (repeat); frames: reference, size_aware, metric.",
    ),
    plot: Plot("Also draw every fitted distribution to this PNG.") = None,
    json_report: Json = False,
    quiet: Quiet = False,
) -> None:
    """Fit one cylindrical distribution per relation in DATASET and write them as YAML.

    Implements eq. 24-26 of the paper with small-sample regularisation. Each static relation is fitted in
    the reference-scaled, size-aware and metric frames and keeps the one with the best leave-one-out
    log-likelihood per demonstration in scene metres; prints a table of the parameters and the scores
    (or, with --json, the fitted parameters as JSON on stdout).

    \b
    Example:
      sceneman fit examples/demos.jsonl -o relations.yaml --plot relations.png
    """
    import os

    from sceneman_cli.collection.dataset import stream_fit_records
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import (
        LineReader,
        check_output_format,
        check_output_path,
        check_png_path,
        display_name,
        emit,
    )
    from sceneman_cli.relations.fitting import RelationFitter, group_demonstrations
    from sceneman_cli.relations.modelfile import provenance_for

    fitter = RelationFitter(min_std, kappa_max, frame_overrides(frame or []))
    fitter.check_params()  # before the dataset is read
    if json_report and str(output) == "-":
        raise InputError("--json prints the report on stdout; write the model to a file with -o FILE")
    check_output_path(output, (dataset,))
    if plot is not None:
        if str(output) != "-" and os.path.realpath(plot) == os.path.realpath(output):
            raise InputError(f"{plot}: --plot and --output name the same file")
        check_png_path(plot, (dataset, output))
    check_output_format(output, (".yaml", ".yml"), "a YAML model file")
    # streamed once, line by line: the provenance hash is of exactly what was fitted
    reader = LineReader(dataset)
    grouped = group_demonstrations(stream_fit_records(reader))
    count = sum(len(demos) for demos in grouped.values())
    if not count:
        raise InputError(f"{display_name(dataset)}: no demonstrations to fit")
    provenance = provenance_for(dataset, reader.sha256, count)
    with progress("fitting relations", len(grouped), quiet) as advance:
        models = fitter.fit(grouped, on_relation=lambda _: advance()).models(provenance)
    if str(output) == "-":
        typer.echo(models.to_yaml(), nl=False)
    else:
        models.save(output)
    if plot is not None:
        from sceneman_cli.relations.plotting import plot_models

        plot_models(models, plot)
    if json_report:
        document = models.to_document()
        report = {"output": str(output), "plot": str(plot) if plot else None, **document}
        emit(report)
    elif not quiet:
        source = display_name(dataset)
        stderr_console().print(parameter_table(models, f"{count} demonstrations from {source}"))


def frame_overrides(values: list[str]) -> dict:
    """``--frame`` values as {relation id: FrameKind}; a bare FRAME applies to every static relation."""
    from sceneman_cli.errors import InputError
    from sceneman_cli.relation_catalog import RELATIONS, RelationType
    from sceneman_cli.relations.frames import FrameKind, candidate_frames

    names = ", ".join(k.value for k in candidate_frames(RelationType.STATIC))
    overrides = {}
    for value in values:
        relation, _, name = value.rpartition("=")
        if name not in {k.value for k in FrameKind}:
            raise InputError(f"--frame {value!r}: unknown frame {name!r}; frames: {names}")
        if relation and relation not in RELATIONS:
            raise InputError(
                f"--frame {value!r}: unknown relation {relation!r}; known: {', '.join(RELATIONS)}"
            )
        targets = (
            [relation] if relation else [r for r, s in RELATIONS.items() if s.type is RelationType.STATIC]
        )
        overrides.update(dict.fromkeys(targets, FrameKind(name)))
    return overrides


def parameter_table(models, title: str):
    """A rich table of the fitted parameters, one row per relation."""
    import math

    import numpy as np
    from rich.table import Table

    from sceneman_cli.relation_catalog import RELATIONS

    table = Table(title=title)
    columns = [
        "relation",
        "type",
        "n",
        "mu_r",
        "mu_h",
        "sd_r",
        "sd_h",
        "rho",
        "mu_phi deg",
        "kappa",
        "frame",
        "LOO ref / size / metric",
        "regularised",
    ]
    for column in columns:
        table.add_column(
            column, justify="left" if column in ("relation", "type", "frame", "regularised") else "right"
        )
    for rid, dist in models.distributions.items():
        sd = np.sqrt(np.diag(dist.cov_rh_))
        reg = dist.regularisation_
        flags = [
            name
            for name, key in (("cov floor", "covariance_floored"), ("kappa cap", "kappa_capped"))
            if reg.get(key)
        ]
        cells = [dist.mean_rh_[0], dist.mean_rh_[1], sd[0], sd[1]]
        table.add_row(
            rid,
            RELATIONS[rid].type.value,
            str(dist.n_samples_),
            *(f"{v:.3f}" for v in cells),
            f"{dist.cov_rh_[0, 1] / (sd[0] * sd[1]):+.2f}",
            f"{math.degrees(dist.mu_phi_):.1f}",
            f"{dist.kappa_:.2f}",
            models.frames[rid].frame.value,
            " / ".join(
                "-" if models.frames[rid].scores.get(k) is None else f"{models.frames[rid].scores[k]:.2f}"
                for k in ("reference", "size_aware", "metric")
            )
            if RELATIONS[rid].type.value == "static"
            else "-",
            ", ".join(flags) or "-",
        )
    return table
