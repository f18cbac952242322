"""`sceneman capture`: a scene JSON from one photo of the table with ArUco-marked objects."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import app, info, reports_errors, warn
from sceneman_cli.cli.options import Json, Output, Plot, Quiet


@app.command("capture")
@reports_errors
def capture_cli(
    image: Path = typer.Argument(..., help="Photo of the table (PNG, JPEG ...), at the calibrated size."),
    camera: Path = typer.Option(..., "--camera", "-c", help="Intrinsics (ROS camera_info YAML)."),
    markers: Path = typer.Option(..., "--markers", help="Marker catalog (markers.yaml)."),
    output: Output("Scene JSON to write ('-' for stdout).") = ...,
    plot: Plot("Also draw the detections and object axes to this PNG.") = None,
    json_report: Json = False,
    quiet: Quiet = False,
) -> None:
    """Detect the markers in IMAGE and write the scene: every visible catalogued object and the furniture.

    Objects are localised on the plane of their marker's face (its height above the table follows from
    the catalog), which is far more accurate than a small marker's own pose. Objects whose marker is not
    visible and markers that are not in the catalog are reported; a missing world marker is an error.
    With --json, prints {"output", "located", "missing", "unknown", "warnings"} on stdout.

    \b
    Example:
      sceneman capture photo.jpg -c camera.yaml --markers markers.yaml -o scene.json --plot detections.png
    """
    from sceneman_cli.capture.camera import load_camera
    from sceneman_cli.capture.detect import capture_scene
    from sceneman_cli.capture.markers import load_catalog
    from sceneman_cli.capture.photos import load_image
    from sceneman_cli.capture.scenes import write_scene
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import check_output_format, check_output_path, check_png_path

    if json_report and str(output) == "-":
        raise InputError("--json prints the report on stdout; write the scene to a file with -o FILE")
    inputs = (image, camera, markers)
    check_output_path(output, inputs)
    check_output_format(output, (".json",), "a scene JSON")
    if plot is not None:
        check_png_path(plot, (*inputs, output))
    intrinsics = load_camera(camera)
    catalog, base_dir = load_catalog(markers)
    photo = load_image(image)
    result = capture_scene(photo, intrinsics, catalog, base_dir, str(image))
    write_scene(result.scene, output)
    if plot is not None:
        from sceneman_cli.capture.drawing import draw_capture, write_png

        write_png(draw_capture(photo, intrinsics, result, base_dir), plot)
    by_id = {obj.id: obj for obj in catalog.objects}
    if json_report:
        from sceneman_cli.fileio import emit

        located = [
            {"id": r.entry.id, "support": r.support, "position": r.position.tolist(), "yaw": float(r.yaw)}
            for r in result.located
        ]
        missing = [{"id": oid, "marker": by_id[oid].marker} for oid in result.missing]
        document = {
            "output": str(output),
            "located": located,
            "missing": missing,
            "unknown": [int(m) for m in result.unknown],
            "warnings": result.warnings,
        }
        emit(document)
        return
    for note in result.warnings:
        warn(note, quiet)
    if result.missing:
        listed = ", ".join(f"{oid} (marker {by_id[oid].marker})" for oid in result.missing)
        warn(f"{image}: not visible: {listed}", quiet)
    if result.unknown:
        warn(f"{image}: markers not in {markers}: {', '.join(map(str, result.unknown))}", quiet)
    located = ", ".join(
        r.entry.id if r.support == "table" else f"{r.entry.id} (on {r.support})" for r in result.located
    )
    info(f"located {len(result.located)} of {len(catalog.objects)} objects: {located or 'none'}", quiet)
