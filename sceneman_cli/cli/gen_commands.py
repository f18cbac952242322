"""`sceneman gen-commands`: labelled training sentences for the NER model, from the templates."""

from __future__ import annotations

from enum import Enum
from pathlib import Path

import typer

from sceneman_cli.cli._app import app, info, progress, reports_errors, warn
from sceneman_cli.cli.options import Output, Quiet, Seed

MAX_COMMANDS = 1_000_000  # 6,000 train the shipped model; a million take minutes and ~200 MB


class Split(str, Enum):
    train = "train"
    dev = "dev"
    all = "all"


class Format(str, Enum):
    jsonl = "jsonl"
    spacy = "spacy"


@app.command("gen-commands")
@reports_errors
def gen_commands_cli(
    count: int = typer.Option(..., "-n", "--count", help="Number of commands to write."),
    output: Output("Commands to write: .jsonl ('-' for stdout) or, with --format spacy, .spacy.") = ...,
    seed: Seed = 0,
    split: Split = typer.Option(Split.train, "--split", help="Templates and object names to draw from."),
    objects: Path | None = typer.Option(None, "--objects", help="Use only the object names of this scene."),
    output_format: Format = typer.Option(Format.jsonl, "--format", help="jsonl lines or a spaCy DocBin."),
    templates: Path | None = typer.Option(None, "--templates", help="Template folder [default: shipped]."),
    quiet: Quiet = False,
) -> None:
    """Write labelled commands: text with REL, TRG and REF character spans.

    Train and dev draw on disjoint sentence templates and object names, so a dev score measures
    generalisation. Spans are checked against spaCy's tokenizer; misaligned commands are dropped and
    counted on stderr.

    \b
    Example:
      sceneman gen-commands -n 6000 --seed 1 --split train -o train.jsonl
    """

    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import check_output_format, check_output_path, emit, write_atomic_bytes
    from sceneman_cli.language.generate import generate_commands, iter_docs
    from sceneman_cli.language.templates import default_templates_dir, load_templates

    if not 1 <= count <= MAX_COMMANDS:
        raise InputError(f"-n: must be from 1 to {MAX_COMMANDS:,} (got {count})")
    template_files = [
        (templates or default_templates_dir()) / n
        for n in ("relations.yaml", "commands.yaml", "objects.yaml")
    ]
    check_output_path(output, (*([objects] if objects else []), *template_files))
    if output_format is Format.spacy and str(output) == "-":
        raise InputError("--format spacy writes a binary file; give -o FILE.spacy")
    what = "a spaCy DocBin" if output_format is Format.spacy else "JSONL (a command a line)"
    check_output_format(output, (f".{output_format.value}",), what)
    names = None
    if objects is not None:
        from sceneman_cli.scene import load_scene

        names = sorted({obj.name for obj in load_scene(objects).objects if obj.movable})
        if len(names) < 4:
            raise InputError(
                f"{objects}: needs at least 4 movable objects to draw commands from (has {len(names)})"
            )
    with progress("generating commands", count, quiet) as step:
        report = generate_commands(
            load_templates(templates), count, seed, split.value, names, on_command=step
        )
    if report.misaligned:
        warn(f"dropped {len(report.misaligned)} command(s) whose spans do not fall on token boundaries, "
             f"e.g. {report.misaligned[0]}", quiet)  # fmt: skip
    if output_format is Format.spacy:
        import spacy
        from spacy.tokens import DocBin

        nlp = spacy.blank("en")
        write_atomic_bytes(output, DocBin(docs=iter_docs(nlp, report.commands)).to_bytes())
    else:
        emit([c.to_dict() for c in report.commands], "jsonl", output)
    where = "" if str(output) == "-" else f" to {output}"
    info(f"wrote {len(report.commands)} commands ({split.value} split){where}", quiet)
