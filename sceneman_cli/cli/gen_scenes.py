"""`sceneman gen-scenes`: write the tabletop scenes and meshes that demonstrations are recorded on."""

from __future__ import annotations

from sceneman_cli.cli._app import app, info, reports_errors
from sceneman_cli.cli.options import Force, Output, Quiet, Seed


@app.command("gen-scenes")
@reports_errors
def gen_scenes_cli(
    output: Output("Folder to write meshes/ and scenes/ into.") = ...,
    seed: Seed = 0,
    force: Force = False,
    quiet: Quiet = False,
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
