"""`sceneman concepts import-emlab`: the EMLab office run, read in its original layout, as steps."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import info, progress, reports_errors, warn
from sceneman_cli.cli.concepts._app import check_step_file, concepts_app, write_jsonl
from sceneman_cli.cli.options import Output, Quiet


@concepts_app.command("import-emlab")
@reports_errors
def import_emlab_cli(
    folder: Path = typer.Argument(..., metavar="DIR", help="spco_emlab folder (or its unpacked layout)."),
    output: Output("Step file to write (JSONL, '-' for stdout).") = ...,
    synsets: Path | None = typer.Option(None, "--synsets", help="imagenet_synsets.tsv (found next to DIR)."),
    quiet: Quiet = False,
) -> None:
    """Convert position_data/, feature_vector/ and word/ into one step per line.

    Objects become {ImageNet label: probability}; the archive is read in place, never unpacked. A .txt
    file in those folders whose name has no step number is skipped with a warning.

    \b
    Example:
      sceneman concepts import-emlab ../shared/datasets/spco_emlab -o emlab.jsonl
    """
    from sceneman_cli.concepts.emlab import find_run, read_run

    run = find_run(folder, synsets)
    check_step_file(output, run.inputs)
    with progress("reading the run", None, quiet) as advance:
        steps = read_run(run, on_file=advance, on_warning=lambda text: warn(text, quiet))
    write_jsonl(output, steps, run.inputs)
    named = sum(1 for s in steps if s["words"])
    info(f"{len(steps)} steps, {named} with words", quiet)
