"""`sceneman concepts simulate`: robot steps in a simulated home, with their true places."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import info, reports_errors
from sceneman_cli.cli.concepts._app import check_step_file, concepts_app, write_jsonl
from sceneman_cli.cli.options import Output, Quiet, Seed


@concepts_app.command("simulate")
@reports_errors
def simulate_cli(
    output: Output("Step file to write (JSONL, '-' for stdout).") = ...,
    steps: int = typer.Option(2000, "--steps", "-n", min=1, max=1_000_000, help="Number of steps."),
    seed: Seed = 0,
    word_rate: float = typer.Option(0.1, "--word-rate", min=0.0, max=1.0, help="Share of place steps named."),
    truth: Path | None = typer.Option(None, "--truth", help="Also write the simulator's truth (JSON)."),
    quiet: Quiet = False,
) -> None:
    """Simulate a robot's log in a nine-place home: poses, detections with depth, place words.

    The home is laid out like the paper's Fig. 4.

    Each step carries its true `place` (null between places) so that `concepts eval` can score itself;
    --truth writes each place's name, pose and three most typical objects (for the Table 3 score).

    \b
    Example:
      sceneman concepts simulate -o steps.jsonl --truth truth.json --seed 0
    """
    from sceneman_cli.concepts.simulate import simulate_home
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import check_output_format, check_output_path, emit

    check_step_file(output)
    if truth is not None:
        if str(truth) == "-":
            raise InputError(
                "--truth -: the truth is written to a file, not to standard output; give a file name"
            )
        check_output_path(truth, stdout=False)
        if str(output) != "-" and output.resolve() == truth.resolve():
            raise InputError(f"{truth}: --truth and --output must be different files")
        check_output_format(truth, (".json",), "JSON")
    records, facts = simulate_home(steps, seed, word_rate)
    write_jsonl(output, records)
    if truth is not None:
        emit(facts, dest=truth)
    named = sum(1 for r in records if r["words"])
    info(f"{len(records)} steps, {named} with words, {len(facts['places'])} places", quiet)
