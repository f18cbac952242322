"""`sceneman markers print|board|check|render`: printable marker sheets, catalog checks and synthetic
photos of a catalog's objects."""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from sceneman_cli.cli._app import info, printable, reports_errors, stderr_console, sub_app, warn
from sceneman_cli.cli.options import Json, Output, Quiet, Seed

markers_app = sub_app(
    "markers",
    "Markers: print a catalog's markers or a calibration board, check a catalog, render a test photo.",
)


class Paper(str, Enum):
    """Sheet sizes (``capture.sheet.PAPERS_MM``)."""

    a4 = "a4"
    a3 = "a3"
    letter = "letter"
    a2 = "a2"


Dpi = Annotated[int, typer.Option("--dpi", min=72, max=1200, help="Printer resolution (pixels per inch).")]


@markers_app.command("print")
@reports_errors
def print_cli(
    catalog: Path = typer.Argument(..., help="Marker catalog (markers.yaml)."),
    output: Output("PNG to write (more pages get -2, -3 ...) or a PDF (vector, one page a sheet).") = ...,
    dpi: Dpi = 300,
    paper: Paper = typer.Option(Paper.a4, "--paper", case_sensitive=False, help="Sheet size."),
    quiet: Quiet = False,
) -> None:
    """A printable sheet of the catalog's markers at their true sizes, labelled with object names.

    Print at 100 % (no "fit to page") and check the 100 mm scale bar with a ruler. A PDF holds every
    page at the paper's size, drawn as vectors (--dpi is for PNG).

    \b
    Example:
      sceneman markers print markers.yaml -o sheet.pdf --paper letter
    """
    from sceneman_cli.capture.markers import load_catalog
    from sceneman_cli.capture.sheet import pdf_bytes, png_bytes, render_sheets
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import check_output_path, check_png_path, write_atomic_bytes

    if output.suffix.lower() == ".pdf":
        check_output_path(output, (catalog,))
        if output.exists() and output.read_bytes()[:5] != b"%PDF-":
            raise InputError(f"{output}: exists and is not a PDF; refusing to overwrite it")
        loaded, _ = load_catalog(catalog)
        document, papers = pdf_bytes(loaded, paper.value)
        write_atomic_bytes(output, document)
        info(f"wrote {output} ({len(papers)} {papers[0].upper()} page{'s' * (len(papers) > 1)})", quiet)
        return
    check_png_path(output, (catalog,))
    loaded, _ = load_catalog(catalog)
    pages = render_sheets(loaded, dpi, paper.value)
    paths = [output] + [
        output.with_name(f"{output.stem}-{k}{output.suffix}") for k in range(2, len(pages) + 1)
    ]
    for path in paths[1:]:
        check_png_path(path, (catalog,))
    for (page, sheet_paper), path in zip(pages, paths, strict=True):
        write_atomic_bytes(path, png_bytes(page, dpi))
        info(f"wrote {path} ({sheet_paper.upper()}, {dpi} dpi)", quiet)


@markers_app.command("board")
@reports_errors
def board_cli(
    board: str = typer.Argument(..., help="The board, as `sceneman calibrate --board` takes it."),
    output: Output("PNG to write.") = ...,
    dpi: Dpi = 300,
    paper: Paper = typer.Option(
        Paper.a4, "--paper", case_sensitive=False, help="Sheet size (a larger one if it must)."
    ),
    quiet: Quiet = False,
) -> None:
    """A printable calibration board at true size (chessboard, ChArUco, circle grid) for `sceneman calibrate`.

    Glue the print flat onto something rigid; measure a square and give that size to --board.

    \b
    Example:
      sceneman markers board charuco:5x7:0.04:0.03:DICT_4X4_50 -o board.png
    """
    from sceneman_cli.capture.calibration import parse_board
    from sceneman_cli.capture.sheet import png_bytes, render_board
    from sceneman_cli.fileio import check_png_path, write_atomic_bytes

    check_png_path(output)
    spec = parse_board(board)
    for note in spec.warnings():
        warn(note, quiet)
    page, sheet_paper = render_board(spec, dpi, paper.value)
    write_atomic_bytes(output, png_bytes(page, dpi))
    info(f"wrote {output} ({sheet_paper.upper()}, {dpi} dpi)", quiet)


@markers_app.command("check")
@reports_errors
def check_cli(
    catalog: Path = typer.Argument(..., help="Marker catalog (markers.yaml)."),
    json_report: Json = False,
    quiet: Quiet = False,
) -> None:
    """Validate a catalog and list its markers with the height of each marker's face above the table.

    With --json, prints {"catalog", "dictionary", "world", "objects", "furniture"} on stdout.

    \b
    Example:
      sceneman markers check markers.yaml
    """
    from sceneman_cli.capture.markers import load_catalog

    loaded, base_dir = load_catalog(catalog)
    objects = [
        {
            "marker": obj.marker,
            "size_mm": obj.size * 1000,
            "id": obj.id,
            "name": obj.name,
            "face_height_mm": obj.marker_height(base_dir) * 1000,
            "movable": obj.movable,
        }
        for obj in loaded.objects
    ]
    document = {
        "catalog": str(catalog),
        "dictionary": loaded.dictionary,
        "world": {"marker": loaded.world.marker, "size_mm": loaded.world.size * 1000},
        "objects": objects,
        "furniture": [item.id for item in loaded.furniture],
    }
    if json_report:
        from sceneman_cli.fileio import emit

        emit(document)
        return
    if quiet:
        return
    stderr_console().print(_table(document))
    info(f"{catalog}: ok ({len(objects)} objects, {len(document['furniture'])} furniture)")


@markers_app.command("render")
@reports_errors
def render_cli(
    catalog: Path = typer.Argument(..., help="Marker catalog (markers.yaml)."),
    camera: Path = typer.Option(..., "--camera", "-c", help="Intrinsics (ROS camera_info YAML)."),
    poses: Path = typer.Option(
        ..., "--poses", metavar="JSON", help="Where the camera and each catalogued object stand."
    ),
    output: Output("PNG photo to write.") = ...,
    seed: Seed = 0,
    quiet: Quiet = False,
) -> None:
    """Render the photo the camera would take of the table with the catalog's objects standing as the poses
    file says: the world marker, each object as its box or cylinder with its marker on top, lens
    distortion, blur and sensor noise (the seed draws the noise). Test a catalog before printing it:
    `sceneman capture` on the photo should find every object where the poses put it.

    The poses file: {"eye": [x, y, z], "look_at": [x, y, z], "objects": {ID: {"x", "y", "yaw", "support"}},
    "markers": [{"id", "size", "x", "y"}]}, metres and radians in the world marker's frame; "support" is
    the height an object stands on, "markers" optional stray markers.

    \b
    Example:
      sceneman markers render datasets/capture/markers.yaml -c examples/capture/camera.yaml \\
        --poses examples/capture/poses.json -o photo.png
    """
    from sceneman_cli.capture.camera import load_camera
    from sceneman_cli.capture.drawing import write_png
    from sceneman_cli.capture.markers import load_catalog
    from sceneman_cli.capture.synthetic import render_photo
    from sceneman_cli.fileio import check_output_format, check_output_path

    check_output_format(output, (".png",), "a PNG photo")
    check_output_path(output, (catalog, camera, poses))
    loaded, base_dir = load_catalog(catalog)
    image = render_photo(load_camera(camera), loaded, base_dir, poses, seed)
    write_png(image, output)
    info(f"wrote {output} ({image.shape[1]} x {image.shape[0]})", quiet)


def _table(document: dict):
    from rich.table import Table
    from rich.text import Text

    def cell(text: object) -> Text:  # names come from the file: no markup, no terminal escapes
        return Text(printable(str(text)))

    table = Table(title=cell(f"{document['catalog']}: {document['dictionary']}"))
    for column in ("marker", "size mm", "object", "name", "face height mm", "movable"):
        table.add_column(column)
    world = document["world"]
    table.add_row(str(world["marker"]), f"{world['size_mm']:g}", "(world)", "", "0", "")
    for row in document["objects"]:
        table.add_row(
            str(row["marker"]),
            f"{row['size_mm']:g}",
            cell(row["id"]),
            cell(row["name"]),
            f"{row['face_height_mm']:.1f}",
            str(row["movable"]),
        )
    return table
