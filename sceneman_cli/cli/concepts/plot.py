"""`sceneman concepts plot`: the map of learned concepts (like the paper's Fig. 5)."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import info, reports_errors
from sceneman_cli.cli.concepts._app import ConceptsModel, concepts_app
from sceneman_cli.cli.options import Output, Quiet


@concepts_app.command("plot")
@reports_errors
def plot_cli(
    model_file: ConceptsModel = ...,
    output: Output("PNG to write.") = ...,
    steps_file: str | None = typer.Option(None, "--steps", help="Steps to draw, coloured by concept."),
    occupancy: Path | None = typer.Option(
        None, "--map", help="ROS map YAML (e.g. spco_emlab/map/emlab.yaml)."
    ),
    top: int = typer.Option(10, "--top", min=1, max=20, help="How many of the largest concepts to draw."),
    quiet: Quiet = False,
) -> None:
    """Each concept's position Gaussian (2-sigma ellipse, heading arrow), its words and objects, the trace.

    \b
    Example:
      sceneman concepts plot -m concepts.npz --steps train.jsonl -o map.png
    """
    from sceneman_cli.concepts.model import load_model
    from sceneman_cli.concepts.plotting import plot_concepts, read_map_yaml
    from sceneman_cli.concepts.steps import read_steps
    from sceneman_cli.fileio import check_png_path

    inputs = [steps_file, model_file]
    if occupancy is not None:
        inputs += [occupancy, read_map_yaml(occupancy)[0]]  # the map image may be a PNG too
    check_png_path(output, tuple(p for p in inputs if p is not None))
    model = load_model(model_file)
    positions = assignments = None
    if steps_file is not None:
        data = model.arrays(read_steps(steps_file))
        positions, assignments = data.position, model.predict(data)
    plot_concepts(model, output, positions, assignments, occupancy, top)
    info(f"map of concepts: {output}", quiet)
