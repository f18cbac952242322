"""`sceneman gen-scenes`: write the tabletop scenes and meshes that demonstrations are recorded on."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import QUIET_HELP, app, info, reports_errors


@app.command("gen-scenes")
@reports_errors
def gen_scenes_cli(
    output: Path = typer.Option(..., "--output", "-o", help="Folder to write meshes/ and scenes/ into."),
    seed: int = typer.Option(0, "--seed", min=0, help="Random seed of the layouts."),
    force: bool = typer.Option(False, "--force", help="Replace existing files that have other contents."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help=QUIET_HELP),
) -> None:
    """Write tabletop scenes of household objects (boxes, cylinders, meshes).

    KIT/YCB-style objects in several table layouts, generated from the seed.

    \b
    Example:
      sceneman gen-scenes -o my_datasets --seed 0
    """
    from sceneman_cli.collection.assets import write_scenes

    paths = write_scenes(output, seed, force)
    info(
        f"wrote {len(paths)} scenes under {output / 'scenes'} and their meshes under {output / 'meshes'}",
        quiet,
    )
