"""Printable marker sheets: every catalogued marker at its true size, labelled, with a scale bar.

Pages are laid out at ``dpi`` pixels per inch and written as PNG with that resolution recorded, so a
viewer or printer at 100 % (no "fit to page") reproduces the sizes. A marker that does not fit the paper
gets a page of the smallest ISO A size that holds it.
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


@dataclass(frozen=True)
class SheetItem:
    marker: int
    size: float  # black square side, metres
    label: str
    note: str = ""


def sheet_items(catalog: MarkerCatalog) -> list[SheetItem]:
    world = catalog.world
    items = [SheetItem(world.marker, world.size, f"WORLD {world.marker}", "top edge away from you")]
    items += [SheetItem(o.marker, o.size, f"{o.name} ({o.id}) {o.marker}") for o in catalog.objects]
    return items


def quiet_zone_mm(item: SheetItem, bits: int) -> float:
    """White border around the black square: one module, at least 4 mm, at most 15 mm."""
    return float(np.clip(item.size * 1000 / (bits + 2), 4.0, 15.0))


def render_sheets(catalog: MarkerCatalog, dpi: int, paper: str) -> list[tuple[np.ndarray, str]]:
    """Pages (grey images) with the paper name each is meant for."""
    import cv2

    if paper not in PAPERS_MM:
        raise InputError(f"--paper: expected one of {', '.join(PAPERS_MM)} (got {paper!r})")
    dictionary = get_dictionary(catalog.dictionary)
    px = dpi / 25.4  # pixels per millimetre

    font = LABEL_MM * px / 22.0  # HERSHEY_SIMPLEX capitals are ~22 px tall at scale 1
    thick = max(1, round(font * 1.5))

    def lines(item: SheetItem) -> list[str]:
        return [f"{item.label}  {item.size * 1000:g} mm"] + ([item.note] if item.note else [])

    def footprint(item: SheetItem) -> tuple[float, float]:
        side = item.size * 1000 + 2 * quiet_zone_mm(item, dictionary.markerSize)
        text = max(cv2.getTextSize(t, cv2.FONT_HERSHEY_SIMPLEX, font, thick)[0][0] for t in lines(item)) / px
        return max(side, text), side + 2.2 * LABEL_MM * len(lines(item))

    pages: list[tuple[list[tuple[SheetItem, float, float]], str]] = []
    current: list[tuple[SheetItem, float, float]] = []
    width, height = PAPERS_MM[paper]
    x = y = MARGIN_MM
    row = 0.0
    bottom_reserved = 2.5 * LABEL_MM + 4  # the scale bar
    for item in sheet_items(catalog):
        w, h = footprint(item)
        if w > width - 2 * MARGIN_MM or h > height - 2 * MARGIN_MM - bottom_reserved:
            big = next(
                (
                    name
                    for name in ("a4", "a3", "a2")
                    if w <= PAPERS_MM[name][0] - 2 * MARGIN_MM
                    and h <= PAPERS_MM[name][1] - 2 * MARGIN_MM - bottom_reserved
                ),
                None,
            )
            if big is None:
                raise InputError(f"marker {item.marker} ({item.size * 1000:g} mm) does not fit on A2 paper")
            pages.append(([(item, MARGIN_MM, MARGIN_MM)], big))
            continue
        if x + w > width - MARGIN_MM:
            x, y, row = MARGIN_MM, y + row + GAP_MM, 0.0
        if y + h > height - MARGIN_MM - bottom_reserved:
            pages.append((current, paper))
            current, x, y, row = [], MARGIN_MM, MARGIN_MM, 0.0
        current.append((item, x, y))
        x += w + GAP_MM
        row = max(row, h)
    if current:
        pages.append((current, paper))

    rendered = []
    for items, name in pages:
        pw, ph = PAPERS_MM[name]
        page = np.full((round(ph * px), round(pw * px)), 255, np.uint8)
        for item, left, top in items:
            quiet = quiet_zone_mm(item, dictionary.markerSize)
            side = round(item.size * 1000 * px)
            marker = cv2.aruco.generateImageMarker(dictionary, item.marker, side, borderBits=1)
            outer = item.size * 1000 + 2 * quiet
            x0, y0 = round((left + quiet) * px), round((top + quiet) * px)
            page[y0 : y0 + side, x0 : x0 + side] = marker
            # a light cutting frame around the white border
            cv2.rectangle(
                page,
                (round(left * px), round(top * px)),
                (round((left + outer) * px), round((top + outer) * px)),
                190,
                max(1, thick // 2),
            )
            for k, text in enumerate(lines(item)):
                baseline = round((top + outer + (k + 1) * 1.8 * LABEL_MM) * px)
                cv2.putText(
                    page,
                    text,
                    (round(left * px), baseline),
                    cv2.FONT_HERSHEY_SIMPLEX,
                    font,
                    0,
                    thick,
                    cv2.LINE_AA,
                )
        bar_y = round((ph - MARGIN_MM - 2) * px)
        x0, x1 = round(MARGIN_MM * px), round((MARGIN_MM + SCALE_BAR_MM) * px)
        cv2.rectangle(page, (x0, bar_y - round(2 * px)), (x1, bar_y), 0, -1)
        cv2.putText(
            page,
            "100 mm: print at 100 % (no fit to page) and check this bar",
            (x0, bar_y - round(3 * px)),
            cv2.FONT_HERSHEY_SIMPLEX,
            font * 0.8,
            0,
            thick,
            cv2.LINE_AA,
        )
        rendered.append((page, name))
    return rendered


def png_bytes(page: np.ndarray, dpi: int) -> bytes:
    """PNG with its resolution (pHYs) recorded, so that it prints at true size."""
    import io

    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(page).save(buffer, format="PNG", dpi=(dpi, dpi))
    return buffer.getvalue()
