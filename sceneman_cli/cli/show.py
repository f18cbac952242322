"""`sceneman show`: what a relation model file holds, as a table, JSON or a picture."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import app, info, reports_errors, stderr_console, warn
from sceneman_cli.cli.options import Json, Plot, Quiet


@app.command("show")
@reports_errors
def show_cli(
    model: Path = typer.Argument(..., help="Relation model YAML written by `sceneman fit`."),
    dataset: Path | None = typer.Option(
        None,
        "--dataset",
        "-d",
        help="Demonstrations to draw with --plot (e.g. the dataset it was fitted on).",
    ),
    plot: Plot("Draw every relation's distribution from the model file to this PNG.") = None,
    json_report: Json = False,
    quiet: Quiet = False,
) -> None:
    """List each relation of a model file: type, samples, mu, sigma, kappa and regularisation flags.

    With --plot, draws every relation's distribution from the file itself (no refitting), with the
    demonstrations of --dataset as crosses.

    \b
    Example:
      sceneman show datasets/relations.yaml --plot relations.png --dataset datasets/demos.jsonl
    """
    from sceneman_cli.cli.fit import parameter_table
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import check_png_path, emit
    from sceneman_cli.relations.modelfile import RelationModels

    if dataset is not None and plot is None:
        raise InputError("--dataset only adds demonstrations to a picture; give --plot PNG too")
    if plot is not None:
        check_png_path(plot, (model, *([dataset] if dataset else [])))
    models = RelationModels.load(model)
    demonstrations = _demonstrations(dataset, models, quiet) if dataset is not None else None
    if plot is not None:
        from sceneman_cli.relations.plotting import plot_models

        plot_models(models, plot, demonstrations=demonstrations)
    if json_report:
        emit({"model": str(model), **models.to_document()})
    elif not quiet:
        p = models.provenance
        title = f"{model}: {p['demonstrations']} demonstrations of {p['dataset']} (sceneman {p['sceneman']})"
        stderr_console().print(parameter_table(models, title))
    if plot is not None:
        info(f"wrote {plot}", quiet)


def _demonstrations(dataset: Path, models, quiet: bool) -> dict:
    """Demonstrated (r, phi, h) per relation of the model; warns when the dataset is not the fitted one."""
    import hashlib

    import numpy as np

    from sceneman_cli.collection.dataset import parse_dataset
    from sceneman_cli.fileio import display_name, read_text
    from sceneman_cli.relations.fitting import demonstration_coordinates

    text = read_text(dataset)
    if hashlib.sha256(text.encode("utf-8")).hexdigest() != models.provenance.get("sha256"):
        warn(
            f"{display_name(dataset)} is not the dataset this model was fitted on (its SHA-256 differs)",
            quiet,
        )
    grouped: dict[str, list] = {}
    for record in parse_dataset(text, display_name(dataset)):
        if record.relation in models:
            g = record.geometry
            coords = demonstration_coordinates(
                record.relation,
                g.reference_aabb,
                g.target_bottom_before,
                g.target_bottom_after,
                frame=models.frame(record.relation),
                target_size=g.target_size,
            )
            grouped.setdefault(record.relation, []).append(coords)
    return {rid: np.array(rows) for rid, rows in grouped.items()}
