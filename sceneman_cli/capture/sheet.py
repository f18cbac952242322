"""Printable marker sheets: every catalogued marker at its true size, labelled, with a scale bar.

Pages are laid out at ``dpi`` pixels per inch and written as PNG with that resolution recorded, or as
one vector PDF of pages at the paper's size, so a viewer or printer at 100 % (no "fit to page")
reproduces the sizes. A marker too large for the paper is refused, naming the sheet that holds it; the
markers are packed onto as few pages as a shelf packing finds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sceneman_cli.capture.markers import MarkerCatalog, get_dictionary
from sceneman_cli.errors import InputError

PAPERS_MM = {"a4": (210.0, 297.0), "a3": (297.0, 420.0), "letter": (215.9, 279.4), "a2": (420.0, 594.0)}
MARGIN_MM = 8.0
GAP_MM = 6.0
LABEL_MM = 4.0  # text height
SCALE_BAR_MM = 100.0
SCALE_BAR_SPACE_MM = 2.5 * LABEL_MM + 4  # kept free at the bottom of every page
BOARD_MARGIN_MM = 6.0
# A page in memory: A4 at 1200 dpi is 139 megapixels; A2 at that resolution would take 557 MB.
MAX_PAGE_PIXELS = 150_000_000


@dataclass(frozen=True)
class SheetItem:
    marker: int
    size: float  # black square side, metres
    lines: tuple[str, ...]  # printed under the marker


def sheet_items(catalog: MarkerCatalog) -> list[SheetItem]:
    world = catalog.world
    items = [
        SheetItem(
            world.marker,
            world.size,
            (f"WORLD  #{world.marker}  {world.size * 1000:g} mm", "top edge away from you"),
        )
    ]
    items += [
        SheetItem(o.marker, o.size, (o.name, f"{o.id}  #{o.marker}  {o.size * 1000:g} mm"))
        for o in catalog.objects
    ]
    return items


def quiet_zone_mm(item: SheetItem, bits: int) -> float:
    """White border around the black square: one module, at least 4 mm, at most 15 mm."""
    return float(np.clip(item.size * 1000 / (bits + 2), 4.0, 15.0))


Placed = tuple[SheetItem, float, float]  # an item and its top-left corner on the page, millimetres


class _Pen:
    """Text and sizes on a page of ``dpi`` pixels per inch."""

    def __init__(self, dpi: int):
        import cv2

        self.cv2 = cv2
        self.px = dpi / 25.4  # pixels per millimetre
        self.font = LABEL_MM * self.px / 22.0  # HERSHEY_SIMPLEX capitals are ~22 px tall at scale 1
        self.thick = max(1, round(self.font * 1.5))

    def at(self, x_mm: float, y_mm: float) -> tuple[int, int]:
        return round(x_mm * self.px), round(y_mm * self.px)

    def text_width_mm(self, text: str) -> float:
        width = self.cv2.getTextSize(text, self.cv2.FONT_HERSHEY_SIMPLEX, self.font, self.thick)[0][0]
        return width / self.px

    def write(self, page: np.ndarray, text: str, x_mm: float, y_mm: float, scale: float = 1.0) -> None:
        self.cv2.putText(
            page,
            text,
            self.at(x_mm, y_mm),
            self.cv2.FONT_HERSHEY_SIMPLEX,
            self.font * scale,
            0,
            self.thick,
            self.cv2.LINE_AA,
        )


def _footprint(item: SheetItem, bits: int, pen: _Pen) -> tuple[float, float]:
    """Width and height (mm) of a marker with its white border and labels."""
    side = item.size * 1000 + 2 * quiet_zone_mm(item, bits)
    text = max(pen.text_width_mm(line) for line in item.lines)
    return max(side, text), side + 2.2 * LABEL_MM * len(item.lines)


def _layout(items: list[SheetItem], bits: int, pen: _Pen, paper: str) -> list[tuple[list[Placed], str]]:
    """The items on as few pages of ``paper`` as a shelf packing finds: tallest first, each on the first
    row (of any page) with room for it, else on a new row, else on a new page (first fit by decreasing
    height). An item too large for the paper is an error naming the smallest sheet that holds it (a sheet
    printed "fit to page" would be the wrong size)."""
    width, height = PAPERS_MM[paper]

    def usable_height(name: str) -> float:
        return PAPERS_MM[name][1] - 2 * MARGIN_MM - SCALE_BAR_SPACE_MM

    sized = sorted(((item, *_footprint(item, bits, pen)) for item in items), key=lambda entry: -entry[2])
    pages: list[list[Placed]] = []
    bottoms: list[float] = []  # per page, where its lowest row ends
    rows: list[list] = []  # page, top, height, next free x
    for item, w, h in sized:
        if w > width - 2 * MARGIN_MM or h > usable_height(paper):
            fits = [
                n
                for n in ("a4", "letter", "a3", "a2")
                if w <= PAPERS_MM[n][0] - 2 * MARGIN_MM and h <= usable_height(n)
            ]
            larger = f"give --paper {fits[0]}" if fits else "no sheet here holds it (A2 at most)"
            raise InputError(
                f"marker {item.marker} ({item.size * 1000:g} mm, {w:.0f} mm with its border and label) does "
                f"not fit on {paper.upper()}: {larger}, or use a smaller marker"
            )
        row = next((r for r in rows if r[3] + w <= width - MARGIN_MM and h <= r[2]), None)
        if row is None:
            page = next(
                (
                    k
                    for k, bottom in enumerate(bottoms)
                    if bottom + GAP_MM + h <= MARGIN_MM + usable_height(paper)
                ),
                None,
            )
            if page is None:
                pages.append([])
                bottoms.append(MARGIN_MM - GAP_MM)
                page = len(pages) - 1
            row = [page, bottoms[page] + GAP_MM, h, MARGIN_MM]
            bottoms[page] = row[1] + h
            rows.append(row)
        pages[row[0]].append((item, row[3], row[1]))
        row[3] += w + GAP_MM
    return [(placed, paper) for placed in pages]


def check_page_size(width_mm: float, height_mm: float, dpi: int, paper: str) -> None:
    """Refuse a page of more than MAX_PAGE_PIXELS, saying the highest resolution that paper allows."""
    inches = (width_mm / 25.4) * (height_mm / 25.4)
    if inches * dpi**2 > MAX_PAGE_PIXELS:
        highest = int((MAX_PAGE_PIXELS / inches) ** 0.5)
        raise InputError(
            f"--dpi {dpi}: the {paper.upper()} page would have {inches * dpi**2 / 1e6:.0f} megapixels, more "
            f"than the {MAX_PAGE_PIXELS / 1e6:g} a page may have; give --dpi {highest} or less"
        )


def _draw_page(placed: list[Placed], paper: str, dictionary, pen: _Pen) -> np.ndarray:
    cv2 = pen.cv2
    width, height = PAPERS_MM[paper]
    page = np.full((round(height * pen.px), round(width * pen.px)), 255, np.uint8)
    for item, left, top in placed:
        quiet = quiet_zone_mm(item, dictionary.markerSize)
        side = round(item.size * 1000 * pen.px)
        x0, y0 = pen.at(left + quiet, top + quiet)
        page[y0 : y0 + side, x0 : x0 + side] = cv2.aruco.generateImageMarker(
            dictionary, item.marker, side, borderBits=1
        )
        outer = item.size * 1000 + 2 * quiet
        # a light cutting frame around the white border
        cv2.rectangle(page, pen.at(left, top), pen.at(left + outer, top + outer), 190, max(1, pen.thick // 2))
        for k, line in enumerate(item.lines):
            pen.write(page, line, left, top + outer + (k + 1) * 1.8 * LABEL_MM)
    bar = height - MARGIN_MM - 2
    cv2.rectangle(page, pen.at(MARGIN_MM, bar - 2), pen.at(MARGIN_MM + SCALE_BAR_MM, bar), 0, -1)
    pen.write(page, "100 mm: print at 100 % (no fit to page) and check this bar", MARGIN_MM, bar - 3, 0.8)
    return page


def render_sheets(catalog: MarkerCatalog, dpi: int, paper: str) -> list[tuple[np.ndarray, str]]:
    """Pages (grey images) with the paper name each is meant for."""
    if paper not in PAPERS_MM:
        raise InputError(f"--paper: expected one of {', '.join(PAPERS_MM)} (got {paper!r})")
    dictionary = get_dictionary(catalog.dictionary)
    pen = _Pen(dpi)
    pages = _layout(sheet_items(catalog), dictionary.markerSize, pen, paper)
    for _, name in pages:
        check_page_size(*PAPERS_MM[name], dpi, name)
    return [(_draw_page(placed, name, dictionary, pen), name) for placed, name in pages]


def render_board(spec, dpi: int, paper: str) -> tuple[np.ndarray, str]:
    """A calibration board (``calibration.BoardSpec``: chessboard, ChArUco or circle grid) at true size on
    the smallest fitting page.

    The page is ``paper`` upright or turned, else a larger ISO A size.
    """
    import cv2

    if paper not in PAPERS_MM:
        raise InputError(f"--paper: expected one of {', '.join(PAPERS_MM)} (got {paper!r})")
    from sceneman_cli.capture.calibration import CIRCLE_GRIDS, circle_grid_extent, circle_grid_image

    pen = _Pen(dpi)
    if spec.kind in CIRCLE_GRIDS:
        board_mm = tuple(side * 1000 for side in circle_grid_extent(spec))
    else:
        squares = (spec.cols + 1, spec.rows + 1) if spec.kind == "chessboard" else (spec.cols, spec.rows)
        board_mm = (squares[0] * spec.square * 1000, squares[1] * spec.square * 1000)
    margin = BOARD_MARGIN_MM
    need = (board_mm[0] + 2 * margin, board_mm[1] + 2 * margin + SCALE_BAR_SPACE_MM)
    for name in [paper] + [n for n in ("a4", "a3", "a2") if n != paper]:
        fitting = [
            (w, h) for w, h in (PAPERS_MM[name], PAPERS_MM[name][::-1]) if need[0] <= w and need[1] <= h
        ]
        if fitting:
            width, height = fitting[0]
            break
    else:
        raise InputError(f"the board ({board_mm[0]:g} x {board_mm[1]:g} mm) does not fit on A2 paper")
    check_page_size(width, height, dpi, name)
    page = np.full((round(height * pen.px), round(width * pen.px)), 255, np.uint8)
    size_px = (round(board_mm[0] * pen.px), round(board_mm[1] * pen.px))
    if spec.kind == "chessboard":
        cell = np.add.outer(np.arange(squares[1]), np.arange(squares[0])) % 2 == 1  # top-left square black
        board = cv2.resize(np.where(cell, 255, 0).astype(np.uint8), size_px, interpolation=cv2.INTER_NEAREST)
    elif spec.kind == "charuco":
        board = spec.charuco_board().generateImage(size_px, marginSize=0)
    else:
        board = circle_grid_image(spec, pen.px * 1000)
    x0, y0 = pen.at(margin, margin)
    page[y0 : y0 + board.shape[0], x0 : x0 + board.shape[1]] = board
    bar = height - margin - 2
    cv2.rectangle(page, pen.at(margin, bar - 2), pen.at(margin + SCALE_BAR_MM, bar), 0, -1)
    pen.write(
        page, f"100 mm: print at 100 % and check this bar.   --board {spec.label}", margin, bar - 3, 0.8
    )
    return page, name


def png_bytes(page: np.ndarray, dpi: int) -> bytes:
    """PNG with its resolution (pHYs) recorded, so that it prints at true size."""
    import io

    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(page).save(buffer, format="PNG", dpi=(dpi, dpi))
    return buffer.getvalue()


def _marker_path(dictionary, marker: int, left: float, top: float, side: float):
    """The marker's black modules as one filled path (rows of abutting squares merged into rectangles),
    in page millimetres; one path, so that no viewer draws seams between neighbouring modules."""
    import cv2
    from matplotlib.path import Path as VectorPath

    modules = cv2.aruco.generateImageMarker(dictionary, marker, dictionary.markerSize + 2, borderBits=1) == 0
    module = side / len(modules)
    vertices, codes = [], []
    for r, row in enumerate(modules):
        edges = np.flatnonzero(np.diff(np.concatenate([[0], row.astype(np.int8), [0]])))
        for start, stop in zip(edges[::2], edges[1::2], strict=True):
            x0, x1 = left + start * module, left + stop * module
            y0, y1 = top + r * module, top + (r + 1) * module
            vertices += [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]
            codes += [VectorPath.MOVETO, VectorPath.LINETO, VectorPath.LINETO, VectorPath.LINETO]
            codes.append(VectorPath.CLOSEPOLY)
    return VectorPath(vertices, codes)


def pdf_bytes(catalog: MarkerCatalog, paper: str) -> tuple[bytes, list[str]]:
    """The sheets as one vector PDF, a page of ``paper`` each at true size (PDF units are points, 1/72
    inch: a 50 mm marker is 141.73 units wide), and the paper name of each page."""
    import io

    from matplotlib.backends.backend_pdf import PdfPages
    from matplotlib.patches import PathPatch, Rectangle

    from sceneman_cli.plotting import pyplot

    if paper not in PAPERS_MM:
        raise InputError(f"--paper: expected one of {', '.join(PAPERS_MM)} (got {paper!r})")
    plt = pyplot()
    dictionary = get_dictionary(catalog.dictionary)
    pages = _layout(sheet_items(catalog), dictionary.markerSize, _Pen(300), paper)
    label_pt = LABEL_MM / 25.4 * 72
    buffer = io.BytesIO()
    # no creation date: the same catalog gives the same bytes
    with PdfPages(buffer, metadata={"Creator": "sceneman markers print", "CreationDate": None}) as pdf:
        for placed, name in pages:
            width, height = PAPERS_MM[name]
            fig = plt.figure(figsize=(width / 25.4, height / 25.4))
            ax = fig.add_axes((0, 0, 1, 1))
            ax.set_xlim(0, width)
            ax.set_ylim(height, 0)  # millimetres from the top-left corner, as on the PNG pages
            ax.axis("off")
            for item, left, top in placed:
                quiet = quiet_zone_mm(item, dictionary.markerSize)
                side = item.size * 1000
                path = _marker_path(dictionary, item.marker, left + quiet, top + quiet, side)
                ax.add_patch(PathPatch(path, facecolor="black", edgecolor="none", lw=0))
                outer = side + 2 * quiet
                ax.add_patch(Rectangle((left, top), outer, outer, fill=False, edgecolor="0.75", lw=0.4))
                for k, line in enumerate(item.lines):
                    ax.text(left, top + outer + (k + 1) * 1.8 * LABEL_MM, line, fontsize=label_pt)
            bar = height - MARGIN_MM - 2
            ax.add_patch(Rectangle((MARGIN_MM, bar - 2), SCALE_BAR_MM, 2, facecolor="black", lw=0))
            note = "100 mm: print at 100 % (no fit to page) and check this bar"
            ax.text(MARGIN_MM, bar - 3, note, fontsize=0.8 * label_pt)
            pdf.savefig(fig)
            plt.close(fig)
    return buffer.getvalue(), [name for _, name in pages]
