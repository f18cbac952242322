"""`sceneman eval-placement`: judge placements by geometry alone, structured and end to end."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import app, progress, reports_errors, stderr_console
from sceneman_cli.cli.options import Json, Model, Ner, Quiet, Seed
from sceneman_cli.placement.options import DEFAULT_SAMPLES


@app.command("eval-placement")
@reports_errors
def eval_placement_cli(
    cases: Path | None = typer.Argument(
        None, help="JSONL cases: scene, relation, target, references and optionally the command said."
    ),
    scenes: Path | None = typer.Option(
        None, "--scenes", help="Instead of CASES: random structured requests on these scene files."
    ),
    per_relation: int = typer.Option(
        20, "--per-relation", min=1, help="Requests per relation with --scenes."
    ),
    model: Model("Relation models YAML [default: shipped].") = None,
    ner: Ner = None,
    samples: int = typer.Option(DEFAULT_SAMPLES, "--samples", "-k", help="Candidates per placement."),
    seed: Seed = 0,
    json_report: Json = False,
    quiet: Quiet = False,
) -> None:
    """Place every case and judge it by the plain geometric reading of its relation.

    Prints the report as JSON on stdout (valid share per mode and relation, every failure with its
    reasons) and a table on stderr (none with --json). Cases with a command are also run end to end.
    --seed draws the placements (and the --scenes requests).

    \b
    Example:
      sceneman eval-placement datasets/placement_eval/commands.jsonl
    """
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import emit
    from sceneman_cli.placement.judged_cases import evaluate_placements, generated_cases, read_placement_cases
    from sceneman_cli.placement.options import check_samples
    from sceneman_cli.relations.modelfile import RelationModels, default_model_path
    from sceneman_cli.scene import load_scene

    check_samples(samples)
    if (cases is None) == (scenes is None):
        raise InputError("give CASES or --scenes FOLDER (not both)")
    models = RelationModels.load(model or default_model_path())
    loaded = {}
    if scenes is not None:
        if not scenes.is_dir():
            raise InputError(f"{scenes}: not a folder of scene files")
        loaded = {p.name: load_scene(p) for p in sorted(scenes.glob("*.json"))}
        if not loaded:
            raise InputError(f"{scenes}: no *.json scene files")
        case_list = generated_cases(loaded, per_relation, seed)
    else:
        case_list = read_placement_cases(cases)

    def scene_for(name: str):
        if name not in loaded:
            loaded[name] = load_scene(cases.parent / name)
        return loaded[name]

    parser = None
    if any(c.command for c in case_list):
        from sceneman_cli.language.pipeline import CommandParser

        parser = CommandParser(ner, seed=seed)
    with progress("placing", len(case_list), quiet) as advance:
        report = evaluate_placements(case_list, scene_for, models, samples, seed, parser, lambda: advance())
    document = report.to_dict()
    emit(document)
    if not (quiet or json_report):
        from rich.table import Table

        modes = list(document["modes"])
        table = Table(title=f"{len(case_list)} placements judged by geometry")
        table.add_column("relation")
        for mode in modes:
            table.add_column(f"{mode} valid", justify="right")
        rows = ["all", *dict.fromkeys(r for m in modes for r in document["modes"][m]["relations"])]
        for row in rows:
            cells = []
            for mode in modes:
                tally = (
                    document["modes"][mode]["all"]
                    if row == "all"
                    else document["modes"][mode]["relations"].get(row)
                )
                cells.append(
                    "-"
                    if tally is None
                    else f"{tally['valid']}/{tally['total']} ({100 * tally['share']:.1f} %)"
                )
            table.add_row(row, *cells)
        stderr_console().print(table)
