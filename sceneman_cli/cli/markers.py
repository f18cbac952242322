"""`sceneman markers print|check`: printable marker sheets and catalog checks."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import QUIET_HELP, app, info, printable, reports_errors, stderr_console

markers_app = typer.Typer(
    help="Markers: print a catalog's markers or a calibration board, check a catalog.", no_args_is_help=True
)
app.add_typer(markers_app, name="markers")


@markers_app.command("print")
@reports_errors
def print_cli(
    catalog: Path = typer.Argument(..., help="Marker catalog (markers.yaml)."),
    output: Path = typer.Option(..., "--output", "-o", help="PNG to write; more pages get -2, -3 ..."),
    dpi: int = typer.Option(300, "--dpi", help="Printer resolution (pixels per inch), 72-1200."),
    paper: str = typer.Option("a4", "--paper", help="a4, a3, letter or a2."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help=QUIET_HELP),
) -> None:
    """A printable sheet of the catalog's markers at their true sizes, labelled with object names.

    Print at 100 % (no "fit to page") and check the 100 mm scale bar with a ruler.

    \b
    Example:
      sceneman markers print markers.yaml -o sheet.png --dpi 300
    """
    from sceneman_cli.capture.markers import load_catalog
    from sceneman_cli.capture.sheet import png_bytes, render_sheets
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import check_png_path, write_atomic_bytes

    if not 72 <= dpi <= 1200:
        raise InputError(f"--dpi: must be between 72 and 1200 (got {dpi})")
    check_png_path(output, (catalog,))
    loaded, _ = load_catalog(catalog)
    pages = render_sheets(loaded, dpi, paper.lower())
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
    output: Path = typer.Option(..., "--output", "-o", help="PNG to write."),
    dpi: int = typer.Option(300, "--dpi", help="Printer resolution (pixels per inch), 72-1200."),
    paper: str = typer.Option("a4", "--paper", help="a4, a3, letter or a2 (a larger one if it must)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help=QUIET_HELP),
) -> None:
    """A printable calibration board at true size (chessboard or ChArUco) for `sceneman calibrate`.

    Glue the print flat onto something rigid; measure a square and give that size to --board.

    \b
    Example:
      sceneman markers board charuco:5x7:0.04:0.03:DICT_4X4_50 -o board.png
    """
    from sceneman_cli.capture.calibration import parse_board
    from sceneman_cli.capture.sheet import png_bytes, render_board
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import check_png_path, write_atomic_bytes

    if not 72 <= dpi <= 1200:
        raise InputError(f"--dpi: must be between 72 and 1200 (got {dpi})")
    check_png_path(output)
    page, sheet_paper = render_board(parse_board(board), dpi, paper.lower())
    write_atomic_bytes(output, png_bytes(page, dpi))
    info(f"wrote {output} ({sheet_paper.upper()}, {dpi} dpi)", quiet)


@markers_app.command("check")
@reports_errors
def check_cli(
    catalog: Path = typer.Argument(..., help="Marker catalog (markers.yaml)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help=QUIET_HELP),
) -> None:
    """Validate a catalog and list its markers with the height of each marker's face above the table.

    \b
    Example:
      sceneman markers check markers.yaml
    """
    from rich.table import Table
    from rich.text import Text

    from sceneman_cli.capture.markers import load_catalog

    loaded, base_dir = load_catalog(catalog)
    if quiet:
        return

    def cell(text: object) -> Text:  # names come from the file: no markup, no terminal escapes
        return Text(printable(str(text)))

    table = Table(title=cell(f"{catalog}: {loaded.dictionary}"))
    for column in ("marker", "size mm", "object", "name", "face height mm", "movable"):
        table.add_column(column)
    table.add_row(str(loaded.world.marker), f"{loaded.world.size * 1000:g}", "(world)", "", "0", "")
    for obj in loaded.objects:
        height = obj.marker_height(base_dir) * 1000
        table.add_row(
            str(obj.marker),
            f"{obj.size * 1000:g}",
            cell(obj.id),
            cell(obj.name),
            f"{height:.1f}",
            str(obj.movable),
        )
    stderr_console().print(table)
    info(f"{catalog}: ok ({len(loaded.objects)} objects, {len(loaded.furniture)} furniture)")
