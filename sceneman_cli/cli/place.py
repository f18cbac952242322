"""`sceneman place`: a collision-free, stable position for a target fulfilling a relation."""

from __future__ import annotations

from enum import Enum
from pathlib import Path

import typer

from sceneman_cli.cli._app import app, info, reports_errors


class Emit(str, Enum):
    placement = "placement"
    scene = "scene"


@app.command("place")
@reports_errors
def place_cli(
    scene_path: str = typer.Argument(..., metavar="SCENE", help="Scene JSON file, or '-' for stdin."),
    relation: str = typer.Option(..., "--relation", "-r", help="Relation id, e.g. left, on_top, between."),
    target: str = typer.Option(..., "--target", "-t", help="Id of the object to move."),
    refs: list[str] = typer.Option(..., "--ref", help="Id of a reference object (repeat for several)."),
    model: Path | None = typer.Option(None, "--model", "-m", help="Relation models YAML [default: shipped]."),
    samples: int = typer.Option(1000, "--samples", "-k", help="Number of candidates to sample."),
    seed: int = typer.Option(0, "--seed", help="Random seed; the same seed gives the same placement."),
    clearance: float = typer.Option(0.005, help="Minimum free distance to every other object (m)."),
    settle_tolerance: float = typer.Option(
        0.03, help="How far a candidate may be dropped or raised onto a surface (m)."
    ),
    check_all: bool = typer.Option(
        False, "--check-all", help="Check every candidate (full counts), not only the best."
    ),
    emit: Emit = typer.Option(Emit.placement, "--emit", help="Print the placement, or the whole new scene."),
    plot: Path | None = typer.Option(
        None, "--plot", help="Draw top and side views with the candidates to this PNG."
    ),
) -> None:
    """Find a collision-free, stable position for the target that fulfils the relation.

    Samples candidates from the relation's model, discards infeasible ones and picks the best (Sec. V-C of
    the paper). Exit status 1 when no candidate is feasible, 2 for bad input.
    """
    import json

    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import pretty_json
    from sceneman_cli.placement.feasibility import FeasibilityParams
    from sceneman_cli.placement.placer import place
    from sceneman_cli.relations.modelfile import RelationModels, default_model_path
    from sceneman_cli.scene import load_scene

    if clearance < 0 or settle_tolerance <= 0:
        raise InputError(
            f"--clearance must be >= 0 and --settle-tolerance > 0 (got {clearance}, {settle_tolerance})"
        )
    scene = load_scene(scene_path)
    model_path = model or default_model_path()
    if model is None and not model_path.exists():
        raise InputError(f"no default model at {model_path}; run `make models` or pass --model")
    models = RelationModels.load(model_path)
    params = FeasibilityParams(clearance=clearance, settle_tolerance=settle_tolerance)
    result = place(
        scene, relation, target, list(refs), models, samples=samples, seed=seed, params=params,
        check_all=check_all or plot is not None, model_source=str(model_path),
    )  # fmt: skip
    if plot is not None:
        from sceneman_cli.plotting import plot_placement

        plot_placement(scene, result, plot)
        info(f"wrote {plot}")
    if emit is Emit.scene:
        new_scene = scene.moved(target, result.position, base_dir=Path.cwd())
        typer.echo(pretty_json(new_scene.model_dump(mode="json")), nl=False)
    else:
        output = {**result.to_dict(), "model": str(model_path), "seed": seed, "scene": scene_path}
        typer.echo(json.dumps(output, indent=2))
