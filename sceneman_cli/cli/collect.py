"""`sceneman collect`: record demonstrations by following generated instructions (Sec. V-A)."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import app, info, printable, reports_errors, warn
from sceneman_cli.cli.options import Output, Quiet, Seed

SHOWN_KEYS = 10  # keys named when a session recorded nothing


@app.command("collect")
@reports_errors
def collect_cli(
    output: Output("Folder of demonstration folders (created or continued).") = ...,
    source: Path | None = typer.Option(
        None, "--source", help="A folder of photos (replayed in name order) or a scene JSON kept up to date."
    ),
    device: int | None = typer.Option(None, "--device", help="Camera index for a live camera (OpenCV)."),
    camera: Path | None = typer.Option(None, "--camera", "-c", help="Intrinsics YAML (photos, camera)."),
    markers: Path | None = typer.Option(None, "--markers", help="Marker catalog (photos, camera)."),
    relations: list[str] | None = typer.Option(
        None, "--relation", "-r", help="A relation to ask for (repeat for several) [default: all]."
    ),
    seed: Seed = 0,
    preview: Path | None = typer.Option(
        None, "--preview", help="PNG redrawn with the detections of each shot."
    ),
    quiet: Quiet = False,
) -> None:
    """Show an instruction, record the initial scene and one or more after-scenes per key press.

    Keys (one per press on a terminal, or the first letter of each line on stdin, for scripts):
    b records the initial scene, a an after-scene (again for another after-scene of the same
    initial scene), n the next instruction, q quits. Writes NNN_relation/ folders (before.json,
    after_K.json, demo.json) that `sceneman ingest` reads; an interruption loses nothing recorded.
    Several sessions may record into one folder at once. Exit status 1 when nothing was recorded.

    \b
    Example:
      sceneman collect --device 0 -c camera.yaml --markers markers.yaml -o recordings/
    """
    import signal
    import sys

    from sceneman_cli.collection import recording as loop
    from sceneman_cli.errors import InputError, JobFailed
    from sceneman_cli.language.templates import load_templates
    from sceneman_cli.relation_catalog import get_relation

    if (source is None) == (device is None):
        raise InputError("give exactly one of --source (folder of photos or scene JSON) and --device N")
    if device is not None and not 0 <= device <= loop.MAX_DEVICE_INDEX:
        raise InputError(f"--device: a camera index from 0 to {loop.MAX_DEVICE_INDEX} (got {device})")
    for rid in relations or []:
        get_relation(rid)
    if source is not None and not source.exists():
        raise InputError(f"{source}: not found (expected a folder of photos or a scene JSON)")
    images = device is not None or source.is_dir()
    if not images:
        _check_scene_source(source)
    if images and (camera is None or markers is None):
        raise InputError("photos need --camera (intrinsics YAML) and --markers (marker catalog)")
    photos = loop.photo_paths(source) if device is None and images else []
    if photos:
        from sceneman_cli.capture.photos import check_photo

        for path in photos:  # a FIFO or a huge picture among them is refused now, not mid-session
            check_photo(path)
    if preview is not None:
        from sceneman_cli.fileio import check_png_path

        inputs = [p for p in (camera, markers, source if not images else None) if p is not None]
        check_png_path(preview, (*inputs, *photos))
    if images:
        from sceneman_cli.capture.camera import load_camera
        from sceneman_cli.capture.markers import load_catalog

        catalog, base_dir = load_catalog(markers)
        capture = loop.ImageCapture(load_camera(camera), catalog, base_dir, preview)
        scene_source = (
            loop.FolderSource(photos, capture) if device is None else loop.CameraSource(device, capture)
        )
    else:
        scene_source = loop.SceneFileSource(source)
        scene_source.take()  # a scene file that does not load now is refused before the session starts
    writer = loop.DemoWriter(output)
    for folder in writer.recovered:
        info(f"{folder}: completed a demonstration interrupted in a previous session", quiet)
    for folder in writer.abandoned:
        warn(
            f"{folder}: left by an interrupted session before its first after-scene (an initial scene "
            "only); it is not a demonstration: delete it",
            quiet,
        )
    picker = loop.InstructionPicker(load_templates(), seed, relations or None)

    def on_term(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, on_term)
    try:
        report = loop.run_session(scene_source, writer, picker, loop.key_stream(sys.stdin), _speaker(quiet))
    finally:
        signal.signal(signal.SIGTERM, previous)
        if hasattr(scene_source, "close"):
            scene_source.close()
    if not report.samples:
        idle = report.idle_keys
        shown = ", ".join(idle[:SHOWN_KEYS]) + (
            f" and {len(idle) - SHOWN_KEYS} more" if idle[SHOWN_KEYS:] else ""
        )
        keys = f"; keys pressed while no instruction was shown did nothing: {shown}" if idle else ""
        raise JobFailed(f"{output}: nothing recorded (no after-scene){keys}")
    done = f"recorded {report.samples} after-scene(s) in {report.demonstrations} new demonstration(s)"
    info(f"{done} in {output}")


def _check_scene_source(source: Path) -> None:
    """A --source that is a file must be a scene JSON: a photo is refused by name, not as invalid JSON."""
    from sceneman_cli.collection.recording import IMAGE_SUFFIXES
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import MAX_SCENE_BYTES, read_bytes

    head = read_bytes(source, MAX_SCENE_BYTES)[:16]  # refuses a FIFO or a device before reading
    signatures = (b"\x89PNG", b"\xff\xd8\xff", b"BM", b"II*\x00", b"MM\x00*", b"GIF8")
    if source.suffix.lower() in IMAGE_SUFFIXES or head.startswith(signatures) or head[8:12] == b"WEBP":
        raise InputError(
            f"{source}: is a photo; --source takes a folder of photos (replayed in name order) or a scene "
            "JSON"
        )


def _speaker(quiet: bool):
    import sys

    from sceneman_cli.cli._app import stderr_console

    console = stderr_console()

    def say(kind: str, text: str) -> None:
        if kind == "instruction":
            if sys.stderr.isatty():
                from rich.panel import Panel
                from rich.text import Text

                from sceneman_cli.collection.recording import KEYS_HELP

                body = Text.assemble((printable(text), "bold"), "\n\n", KEYS_HELP)  # no markup from names
                console.print(Panel(body, title="instruction"))
            else:
                info(f"instruction: {text}", quiet)
        elif kind == "warn":
            warn(text, quiet)
        else:
            info(text, quiet)

    return say
