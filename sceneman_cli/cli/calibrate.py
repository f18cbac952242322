"""`sceneman calibrate`: camera intrinsics (ROS camera_info YAML) from photos of a calibration board."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import app, info, progress, reports_errors, warn
from sceneman_cli.cli.options import Json, Output, Plot, Quiet


@app.command("calibrate")
@reports_errors
def calibrate_cli(
    images: list[Path] = typer.Argument(..., help="Photos of the board from many angles and distances."),
    board: str = typer.Option(
        ...,
        "--board",
        help="chessboard:COLSxROWS:SQUARE (inner corners, metres), "
        "charuco:SQUARES_XxSQUARES_Y:SQUARE:MARKER:DICTIONARY, circles:COLSxROWS:SPACING (circles a row x "
        "rows) or acircles:COLSxROWS:SPACING (OpenCV's asymmetric grid; SPACING between rows).",
    ),
    output: Output("Camera YAML to write (ROS camera_info).") = ...,
    name: str = typer.Option("camera", "--name", help="camera_name recorded in the file."),
    min_views: int = typer.Option(5, "--min-views", help="Fewest views with the board found (>= 3)."),
    k_coefficients: int = typer.Option(
        2, "--k-coefficients", min=2, max=3, help="Radial coefficients to fit."
    ),
    fix_aspect_ratio: bool = typer.Option(
        False, "--fix-aspect-ratio", help="Square pixels: fx = fy (OpenCV's CALIB_FIX_ASPECT_RATIO)."
    ),
    fix_principal_point: bool = typer.Option(
        False,
        "--fix-principal-point",
        help="The principal point at the image centre (OpenCV's CALIB_FIX_PRINCIPAL_POINT).",
    ),
    zero_tangent: bool = typer.Option(
        False, "--zero-tangent", help="No tangential distortion: p1 = p2 = 0 (CALIB_ZERO_TANGENT_DIST)."
    ),
    plot: Plot("Also draw where in the image the board was seen, view by view, to this PNG.") = None,
    json_report: Json = False,
    quiet: Quiet = False,
) -> None:
    """Estimate the camera matrix and lens distortion with OpenCV and write them as ROS camera_info YAML.

    Reports the RMS reprojection error (pixels) and the share of the image the board covered in some view;
    refuses when too few photos show the whole board. With --json, prints {"output", "rms", "views" (each
    view's RMS reprojection error), "rejected", "coverage", "fixed", "camera"} on stdout.

    \b
    Example:
      sceneman calibrate calib/*.jpg --board chessboard:9x6:0.025 -o camera.yaml --plot coverage.png
    """
    from sceneman_cli.capture.calibration import Fixed, calibrate, distinct_views, parse_board
    from sceneman_cli.capture.camera import save_camera
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import check_output_format, check_output_path, check_png_path

    spec = parse_board(board)
    if min_views < 3:
        raise InputError(f"--min-views: must be >= 3 (got {min_views})")
    check_output_path(output, tuple(images), stdout=False)
    check_output_format(output, (".yaml", ".yml"), "a camera_info YAML")
    if plot is not None:
        check_png_path(plot, (*images, output))
    for note in spec.warnings():
        warn(note, quiet)
    fixed = Fixed(fix_aspect_ratio, fix_principal_point, zero_tangent)

    def duplicate(source: str, first: str) -> None:
        same = "given more than once" if source == first else f"the same photo as {first}"
        warn(f"{source}: {same}; counted once", quiet)

    with progress("finding the board", len(images), quiet) as advance:
        views = distinct_views(images, duplicate)
        result = calibrate(views, spec, min_views, k_coefficients, name, on_view=advance, fixed=fixed)
    save_camera(result.camera, output)
    if plot is not None:
        from sceneman_cli.capture.coverage import plot_coverage

        plot_coverage(result, plot)
    for source in result.rejected:
        warn(f"{source}: board not found; view not used", quiet)
    median = sorted(result.view_errors.values())[len(result.view_errors) // 2]
    for source, error in result.view_errors.items():
        if error > 3 * median and error > 0.5:
            warn(f"{source}: reprojection error {error:.2f} px (median {median:.2f}); a blurred view?", quiet)
    fx, fy = result.camera.focal
    cx, cy = result.camera.matrix[0, 2], result.camera.matrix[1, 2]
    if json_report:
        import dataclasses

        from sceneman_cli.fileio import emit

        camera = {
            "width": int(result.camera.width),
            "height": int(result.camera.height),
            "fx": fx,
            "fy": fy,
            "cx": float(cx),
            "cy": float(cy),
            "distortion": result.camera.distortion.tolist(),
        }
        views = {source: float(error) for source, error in result.view_errors.items()}
        document = {
            "output": str(output),
            "rms": float(result.rms),
            "views": views,
            "rejected": result.rejected,
            "coverage": result.coverage(),
            "fixed": dataclasses.asdict(fixed),
            "camera": camera,
        }
        emit(document)
        return
    info(
        f"RMS reprojection error {result.rms:.3f} px over {len(result.view_errors)} views (the board covered "
        f"{100 * result.coverage():.0f} % of the image); "
        f"fx={fx:.1f} fy={fy:.1f} cx={cx:.1f} cy={cy:.1f}; wrote {output}",
        quiet,
    )
