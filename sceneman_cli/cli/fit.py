"""`sceneman fit`: fit one cylindrical distribution per relation and write them as YAML."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import QUIET_HELP, app, progress, reports_errors, stderr_console


@app.command("fit")
@reports_errors
def fit_cli(
    dataset: Path = typer.Argument(..., help="JSONL dataset written by `sceneman ingest`."),
    output: Path = typer.Option(..., "--output", "-o", help="YAML model file to write ('-' for stdout)."),
    min_std: float = typer.Option(0.02, help="Floor on the (r, h) standard deviations, in relation units."),
    kappa_max: float = typer.Option(100.0, help="Cap on the von Mises concentration."),
    frame: list[str] | None = typer.Option(
        None,
        "--frame",
        help="Fit in this frame instead of choosing by leave-one-out: FRAME for every static relation, or "
        "RELATION=FRAME (repeat); frames: reference, size_aware, metric.",
    ),
    plot: Path | None = typer.Option(None, "--plot", help="Also draw every fitted distribution to this PNG."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help=QUIET_HELP),
) -> None:
    """Fit one cylindrical distribution per relation in DATASET and write them as YAML.

    Implements eq. 24-26 of the paper with small-sample regularisation. Each static relation is fitted in
    the reference-scaled, size-aware and metric frames and keeps the one with the best leave-one-out
    log-likelihood per demonstration in scene metres; prints a table of the parameters and the scores.
    """
    import math

    from sceneman_cli.collection.dataset import dataset_sha256, read_dataset
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import check_output_path, check_png_path
    from sceneman_cli.relations.fitting import fit_relations
    from sceneman_cli.relations.modelfile import provenance_for

    if not all(math.isfinite(v) and v > 0 for v in (min_std, kappa_max)):
        raise InputError(f"--min-std and --kappa-max must be > 0 (got {min_std}, {kappa_max})")
    if str(dataset) == "-":
        raise InputError("DATASET must be a file: the model's provenance records its content hash")
    if min_std < 1e-4:
        raise InputError(
            f"--min-std: must be >= 0.0001 (got {min_std}); smaller floors leave covariances singular"
        )
    frames = frame_overrides(frame or [])
    check_output_path(output, (dataset,))
    if plot is not None:
        check_png_path(plot, (dataset, output))
    records = read_dataset(dataset)
    if not records:
        raise InputError(f"{dataset}: no demonstrations to fit")
    provenance = provenance_for(dataset, dataset_sha256(dataset), len(records))
    relations = {record.relation for record in records}
    with progress("fitting relations", len(relations), quiet) as advance:
        models = fit_relations(
            records, provenance, min_std, kappa_max, on_relation=lambda _: advance(), frames=frames
        )
    if str(output) == "-":
        typer.echo(models.to_yaml(), nl=False)
    else:
        models.save(output)
    if plot is not None:
        from sceneman_cli.plotting import plot_models

        plot_models(models, plot)
    if not quiet:
        stderr_console().print(parameter_table(models, f"{len(records)} demonstrations from {dataset}"))


def frame_overrides(values: list[str]) -> dict:
    """``--frame`` values as {relation id: FrameKind}; a bare FRAME applies to every static relation."""
    from sceneman_cli.errors import InputError
    from sceneman_cli.relations.catalog import RELATIONS, RelationType
    from sceneman_cli.relations.frames import STATIC_FRAMES, FrameKind

    names = ", ".join(k.value for k in STATIC_FRAMES)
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

    from sceneman_cli.relations.catalog import RELATIONS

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
