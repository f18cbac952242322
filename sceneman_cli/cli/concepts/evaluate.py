"""`sceneman concepts eval`: held-out place words, objects from words, concepts against true places."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import reports_errors, stderr_console
from sceneman_cli.cli.concepts._app import ConceptsModel, concepts_app
from sceneman_cli.cli.options import Quiet
from sceneman_cli.fileio import emit


@concepts_app.command("eval")
@reports_errors
def eval_cli(
    steps_file: str = typer.Argument(..., metavar="STEPS", help="Steps to score (JSONL, '-' for stdin)."),
    model_file: ConceptsModel = ...,
    truth: Path | None = typer.Option(None, "--truth", help="Simulator truth (from `simulate --truth`)."),
    details: bool = typer.Option(False, "--details", help="Also list every word step's prediction."),
    quiet: Quiet = False,
) -> None:
    """Score a model on STEPS: word accuracy from position+objects, objects alone and position alone;
    ARI/NMI when steps carry `place`; top-3 objects per place word with --truth. JSON on stdout.

    \b
    Example:
      sceneman concepts eval held_out.jsonl -m concepts.npz --truth truth.json
    """
    from sceneman_cli.concepts.model import load_model
    from sceneman_cli.concepts.scores import evaluate
    from sceneman_cli.concepts.steps import read_steps
    from sceneman_cli.fileio import parse_json, read_text

    model = load_model(model_file)
    facts = parse_json(read_text(truth), str(truth)) if truth is not None else None
    report = evaluate(model, read_steps(steps_file), facts, str(truth))
    if not quiet:
        lines = []
        for cue, score in (report["word_accuracy"] or {}).items():
            if score["n"]:
                lines.append(
                    f"place word from {cue}: {score['correct']}/{score['n']} = {score['accuracy']:.3f}"
                )
        if "clustering" in report:
            c = report["clustering"]
            lines.append(f"concepts vs places: ARI {c['ari']:.3f}, NMI {c['nmi']:.3f} over {c['n']} steps")
        if "objects_from_words" in report and report["objects_from_words"]["accuracy"] is not None:
            lines.append(f"top-3 objects per place word: {report['objects_from_words']['accuracy']:.3f}")
        stderr_console().print("\n".join(lines) or "nothing to score: no words, places or truth")
    if not details:
        for score in (report["word_accuracy"] or {}).values():
            score.pop("predictions", None)
    emit(report, "scene")
