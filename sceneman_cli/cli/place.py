"""`sceneman place`: a collision-free, stable position for a target fulfilling a relation."""

from __future__ import annotations

from enum import Enum
from pathlib import Path

import typer

from sceneman_cli.cli._app import app, info, report_ambiguity, reports_errors
from sceneman_cli.cli.options import Jobs, Models, Ner, Plot, Quiet, Scheduler, Seed, Strict
from sceneman_cli.placement.options import DEFAULT_SAMPLES, FeasibilityParams

DEFAULTS = FeasibilityParams()


class Emit(str, Enum):
    placement = "placement"
    scene = "scene"


@app.command("place")
@reports_errors
def place_cli(
    scene_path: str | None = typer.Argument(None, metavar="SCENE", help="Scene JSON file, or '-' for stdin."),
    command: str | None = typer.Argument(
        None, metavar="COMMAND", help='e.g. "put the tea next to the milk".'
    ),
    relation: str | None = typer.Option(None, "--relation", "-r", help="Relation id, e.g. left, on_top."),
    target: str | None = typer.Option(None, "--target", "-t", help="Id of the object to move."),
    refs: list[str] | None = typer.Option(
        None, "--ref", help="Id of a reference object (repeat for several)."
    ),
    also: list[str] | None = typer.Option(
        None,
        "--also",
        metavar="RELATION:REF[,REF]",
        help="A further relation the target must fulfil too, e.g. close_to:bowl (repeat for several).",
    ),  # fmt: skip
    batch: Path | None = typer.Option(
        None,
        "--batch",
        metavar="JSONL",
        help='Queries, one JSON line each: {"scene", "command"} or {"scene", "relation", "target", '
        '"references"} (or "relations": [{"relation", "references"}, ...] for a compound request), '
        'optionally "samples" and "seed"; "-" reads stdin. Relative scene paths are '
        "resolved against the batch file's folder (for stdin: the working directory).",
    ),  # fmt: skip
    jobs: Jobs = 1,
    scheduler: Scheduler = None,
    model: Models(
        "Relation models YAML [default: shipped]; repeat it to use several files together (a relation in "
        "one only)."
    ) = None,
    ner: Ner = None,
    templates: Path | None = typer.Option(
        None, "--templates", help="Template folder whose relation phrases ground commands [default: shipped]."
    ),
    samples: int = typer.Option(DEFAULT_SAMPLES, "--samples", "-k", help="Number of candidates to sample."),
    seed: Seed = 0,
    clearance: float = typer.Option(
        DEFAULTS.clearance, help="Minimum free distance to every other object (m)."
    ),
    settle_tolerance: float = typer.Option(
        DEFAULTS.settle_tolerance, help="How far a candidate may drop or rise onto a surface (m)."
    ),
    stability_margin: float = typer.Option(
        DEFAULTS.stability_margin,
        help="How far inside the support the centre of mass must lie (m; at most 1/4 of the footprint).",
    ),
    min_support: float = typer.Option(
        DEFAULTS.min_support, help="Share of the footprint that must rest on the support."
    ),
    check_all: bool = typer.Option(False, "--check-all", help="Check every candidate (full counts)."),
    emit: Emit = typer.Option(Emit.placement, "--emit", help="Print the placement, or the whole new scene."),
    plot: Plot("Draw top and side views with the candidates to a PNG.") = None,
    strict: Strict = False,
    quiet: Quiet = False,
) -> None:
    """Find a collision-free, stable position for the target that fulfils the relation.

    Give a COMMAND in words, or --relation/--target/--ref (and --also for a compound request: every
    relation must hold, the candidates ranked by the product of their densities; a command in words may
    combine relations too, "left of the mint tea and close to the coffee can"). Samples candidates
    from the relation's model, discards infeasible ones and picks the best (Sec. V-C of the paper).
    With --batch, answers one JSON line per query, in the file's order (also with --jobs or --scheduler,
    which answer blocks of 256 lines in parallel; a cluster's workers read the scenes at the same paths).
    An ambiguous grounding is named on stderr (--strict: exit 1). Exit status 1 when no candidate is
    feasible, 2 for bad input.

    \b
    Examples:
      sceneman place examples/scene.json "put the apple tea left of the mint tea"
      sceneman place examples/scene.json -r between -t apple_tea --ref milk --ref orange_juice
      sceneman place examples/scene.json -r left -t apple_tea --ref mint_tea --also close_to:coffee_can
      sceneman place examples/scene.json "put the apple tea left of the mint tea and close to the coffee can"
      sceneman place --batch examples/queries.jsonl
    """

    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import check_png_path
    from sceneman_cli.fileio import emit as write_answer
    from sceneman_cli.parallel import check_workers
    from sceneman_cli.placement.options import check_samples, request_form_problem
    from sceneman_cli.placement.placer import NoFeasiblePlacement
    from sceneman_cli.placement.requests import PlaceOptions, parse_also, place_request, run_batch
    from sceneman_cli.relations.modelfile import RelationModels, default_model_path
    from sceneman_cli.scene import load_scene

    params = FeasibilityParams(
        clearance=clearance,
        settle_tolerance=settle_tolerance,
        stability_margin=stability_margin,
        min_support=min_support,
    )
    check_samples(samples)  # before any loading, so that a batch fails at once
    check_workers(jobs, scheduler)
    structured = relation is not None or target is not None or bool(refs)
    if batch is not None and (scene_path or structured or plot or emit is Emit.scene):
        raise InputError(
            "--batch takes its scenes and commands from the file; drop SCENE, COMMAND and options"
        )
    if batch is None and (jobs != 1 or scheduler is not None):
        raise InputError("--jobs and --scheduler answer the lines of a --batch file; one query runs here")
    if batch is None:
        if scene_path is None:
            raise InputError("give a SCENE (or --batch FILE)")
        problem = request_form_problem(
            command, relation, target, refs, ("a COMMAND", "--relation", "--target", "--ref")
        )
        if problem:
            raise InputError(problem)
    model_paths = model or [default_model_path()]
    if not model and not model_paths[0].exists():
        raise InputError(f"no default model at {model_paths[0]}; run `make models` or pass --model")
    models = RelationModels.load_all(model_paths)
    model_source = " + ".join(str(path) for path in model_paths)
    options = PlaceOptions(samples, seed, params, check_all or plot is not None)

    def parser():
        from sceneman_cli.language.pipeline import CommandParser

        return CommandParser(ner, templates, seed=seed)

    if batch is not None:
        from sceneman_cli.errors import JobFailed

        worst = 0
        for status, output in run_batch(batch, models, options, parser, model_source, jobs, scheduler):
            try:
                report_ambiguity(output, strict, where=f"{batch}:{output['line']}: ", quiet=quiet)
            except JobFailed as exc:
                status, output = exc.status, {"line": output["line"], "error": "; ".join(exc.problems),
                                              "status": int(exc.status)}  # fmt: skip
            worst = max(worst, int(status))
            write_answer(output, "line")
        raise typer.Exit(worst)
    scene = load_scene(scene_path)
    if plot is not None:
        meshes = [scene.mesh_path(o) for o in scene.objects if o.geometry.type == "mesh"]
        check_png_path(plot, (scene_path, *model_paths, *meshes))

    def draw(placement) -> None:
        if plot is not None:
            from sceneman_cli.placement.plotting import plot_placement

            plot_placement(scene, placement, plot)
            info(f"wrote {plot}", quiet)

    try:
        result, output = place_request(
            scene, models, options, relation, target, refs, command=command,
            parser=parser() if command is not None else None, model_source=model_source,
            also=[parse_also(text) for text in also or []],
        )  # fmt: skip
    except NoFeasiblePlacement as failed:
        draw(failed.placement)  # where the candidates were and why each was rejected
        raise
    report_ambiguity(output, strict, quiet=quiet)
    draw(result)
    if emit is Emit.scene:
        new_scene = scene.moved(result.target, result.position, Path.cwd(), result.orientation)
        write_answer(new_scene.model_dump(mode="json"), "scene")
    else:
        write_answer({**output, "scene": scene_path})
