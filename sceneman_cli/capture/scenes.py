"""Writing captured scenes: mesh paths relative to where the file goes, atomically (or to stdout)."""

from __future__ import annotations

from pathlib import Path

from sceneman_cli.scene.model import MeshGeometry, Scene, relative_path


def rebased(scene: Scene, out_dir: Path) -> Scene:
    """The scene with mesh paths rewritten relative to the folder it will be written to."""
    copy = scene.model_copy(deep=True)
    for obj in copy.objects:
        if isinstance(obj.geometry, MeshGeometry):
            obj.geometry.path = relative_path(scene.mesh_path(obj), out_dir)
    return copy.with_base_dir(out_dir)


def scene_text(scene: Scene, out_dir: Path) -> str:
    from sceneman_cli.fileio import pretty_json

    return pretty_json(rebased(scene, out_dir).model_dump(mode="json"))


def write_scene(scene: Scene, path: str | Path) -> None:
    from sceneman_cli.fileio import STDIN, write_atomic, write_stdout

    if str(path) == STDIN:
        write_stdout(scene_text(scene, Path.cwd()))  # a closed stdout is one line, not a silent exit 0
        return
    write_atomic(path, scene_text(scene, Path(path).resolve().parent))
