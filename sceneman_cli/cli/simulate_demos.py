"""`sceneman simulate-demos`: record demonstrations of every relation by a simulated person."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import app, info, progress, reports_errors
from sceneman_cli.cli.options import Output, Quiet, Seed


@app.command("simulate-demos")
@reports_errors
def simulate_demos_cli(
    scenes: Path = typer.Option(..., "--scenes", help="Folder of initial scene JSON files."),
    output: Output("Folder to write demonstration folders into.") = ...,
    seed: Seed = 0,
    scale: int = typer.Option(1, "--scale", help="Record this many times the paper's sample counts."),
    quiet: Quiet = False,
) -> None:
    """Record demonstrations of every relation by a simulated person.

    The policies (in docs/placement.md) perform each relation as a person would. Writes one folder per
    initial scene (before.json, after_*.json, demo.json), ready for `sceneman ingest`. The output
    folder is replaced as a whole, and only if this command made it.

    \b
    Example:
      sceneman simulate-demos --scenes datasets/scenes -o my_demos --seed 0
    """
    from sceneman_cli.collection.simulator import simulate
    from sceneman_cli.errors import InputError
    from sceneman_cli.relation_catalog import paper_counts
    from sceneman_cli.scene import load_scene

    if not 1 <= scale <= 1000:  # 1000 x the paper's 131 demonstrations: hours of simulation already
        raise InputError(f"--scale: must be from 1 to 1000 (got {scale})")
    if not scenes.is_dir():
        raise InputError(f"{scenes}: not a folder of scene files")
    scene_list = [(p.stem, load_scene(p)) for p in sorted(scenes.glob("*.json"))]
    if not scene_list:
        raise InputError(f"{scenes}: no *.json scene files")
    counts = {relation: n * scale for relation, n in paper_counts().items()}
    with progress("demonstrating", sum(counts.values()), quiet) as advance:
        folders = simulate(scene_list, output, seed, counts, on_demo=advance)
    info(f"recorded {sum(counts.values())} demonstrations in {len(folders)} folders under {output}", quiet)
