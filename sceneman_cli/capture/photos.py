"""Reading photos: the one place where capture, calibrate and collect open an image file.

A photo is read only if it is a regular file of at most ``MAX_PHOTO_BYTES`` whose header declares at most
``MAX_PHOTO_PIXELS``: a FIFO would block, ``/dev/zero`` never ends, and a small compressed file can declare
an image of gigabytes. The header is read first (Pillow reads only the header to tell the size); only then
does OpenCV decode the bytes.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from sceneman_cli.errors import InputError

# A webcam frame is about 1 megapixel and 8K video 33; a larger photo is a mistake or an attack. The byte cap
# leaves room for an uncompressed TIFF of that many pixels.
MAX_PHOTO_PIXELS = 40_000_000
MAX_PHOTO_BYTES = 128 * 2**20
PHOTO_FORMATS = "PNG, JPEG, TIFF, BMP or WebP"


def check_photo(path: str | Path) -> Path:
    """``path`` if it is a regular file within the byte cap whose header declares a size within the pixel
    cap; otherwise one line naming it. Only the header is read."""
    from sceneman_cli.fileio import regular_file

    if str(path) == "-":
        raise InputError("-: photos are read from files, not stdin; name the image file")
    checked = regular_file(path, MAX_PHOTO_BYTES)  # never a FIFO, a device or a folder
    width, height = _declared_size(checked)
    if width * height > MAX_PHOTO_PIXELS:
        raise InputError(
            f"{checked}: the image is {width}x{height} ({width * height / 1e6:.0f} megapixels); photos of "
            f"at most {MAX_PHOTO_PIXELS / 1e6:g} megapixels are read"
        )
    return checked


def read_photo(path: str | Path) -> bytes:
    """The bytes of a photo file that :func:`check_photo` accepts."""
    from sceneman_cli.fileio import read_bytes

    return read_bytes(check_photo(path), MAX_PHOTO_BYTES)


def _declared_size(path: Path) -> tuple[int, int]:
    """Width and height from the image's header (Pillow reads only the header), without the pixels."""
    import warnings

    from PIL import Image

    if path.stat().st_size == 0:
        raise InputError(f"{path}: empty file, expected an image ({PHOTO_FORMATS})")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)  # refused by our own, lower cap
            with Image.open(path) as image:
                return image.size
    except Image.DecompressionBombError as exc:  # far beyond our cap; Pillow's message has the count
        import re

        count = re.search(r"\((\d+) pixels\)", str(exc))
        declared = f"{int(count[1]) / 1e6:.0f} megapixels" if count else "too many pixels"
        raise InputError(
            f"{path}: the image declares {declared}; photos of at most {MAX_PHOTO_PIXELS / 1e6:g} "
            "megapixels are read"
        ) from None
    except OSError as exc:
        if exc.errno is not None:  # the system's refusal (e.g. no permission), not a broken header
            raise InputError(f"{path}: cannot read ({exc.strerror})") from None
        raise InputError(f"{path}: not an image that can be read (expected {PHOTO_FORMATS})") from None
    except Exception:  # Pillow's format plugins raise many kinds of error on a broken header
        raise InputError(f"{path}: not an image that can be read (expected {PHOTO_FORMATS})") from None


def decode_photo(data: bytes, source: str) -> np.ndarray:
    """A colour image (BGR) from the bytes :func:`read_photo` checked."""
    from sceneman_cli.capture import opencv

    cv2 = opencv()
    try:
        with _c_libraries_silenced():
            image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    except cv2.error:
        image = None
    if image is None or image.size == 0:
        raise InputError(f"{source}: not an image that can be read (expected {PHOTO_FORMATS})")
    if image.shape[0] * image.shape[1] > MAX_PHOTO_PIXELS:  # a file one library reads unlike the other
        raise InputError(f"{source}: the image has more than {MAX_PHOTO_PIXELS / 1e6:g} megapixels; not read")
    return image


@contextmanager
def _c_libraries_silenced() -> Iterator[None]:
    """libpng and libjpeg print their complaints (``libpng error: ...``) on the process's stderr itself, past
    Python and OpenCV's logger; while a photo is decoded, that stderr is /dev/null."""
    import os
    import sys

    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no stderr to protect (closed)
        yield
        return
    quiet = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(quiet, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(quiet)


def load_image(path: str | Path) -> np.ndarray:
    """A colour image from a photo file; every refusal is one line naming the file."""
    return decode_photo(read_photo(path), str(path))
