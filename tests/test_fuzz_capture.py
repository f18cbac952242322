"""Property-based fuzzing (hypothesis) of the camera commands' inputs: marker catalogs (`markers check` and
`print`), calibration boards (`markers board`, `calibrate` on the shipped example photos) and camera files
(`capture` of the shipped example photo). The contract and the hostile values are in ``fuzzing.py``."""

from __future__ import annotations

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from .conftest import REPO, Cli
from .fuzzing import FAST, SCALE, TRIED, check, hostile_numbers, hostile_strings, mutate, mutations, write

pytestmark = pytest.mark.slow

EXAMPLES = REPO / "examples" / "capture"
CATALOG = REPO / "datasets" / "capture" / "markers.yaml"


def shipped_catalog() -> dict:
    """The example catalog, its mesh path made absolute so that the copy in a temporary folder finds it."""
    document = yaml.safe_load(CATALOG.read_text())
    for obj in document["objects"]:
        if obj["geometry"]["type"] == "mesh":
            obj["geometry"]["path"] = str((CATALOG.parent / obj["geometry"]["path"]).resolve())
    return document


@settings(FAST, max_examples=20 * SCALE)
@given(changes=mutations)
def test_fuzz_marker_catalogs(tmp_path_factory, changes):
    document = shipped_catalog()
    for path, value in changes:
        document = mutate(document, path, value)
    catalog = write(tmp_path_factory, "markers.yaml", yaml.safe_dump(document))
    cli = Cli()
    checked = cli("markers", "check", catalog)
    check(checked)
    if checked.exit_code == 0:  # a catalog that passes must also print
        check(cli("markers", "print", catalog, "-o", catalog.parent / "sheet.png", "--dpi", 72, "-q"))
    TRIED["marker catalogs"] += 1


def _shown(value) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


side = st.one_of(st.integers(0, 60), hostile_numbers).map(_shown)
length = st.one_of(st.sampled_from([0.025, 0.04, 0.03, 25, 0.0001, 0.6]), hostile_numbers).map(_shown)
dictionary = st.one_of(
    st.sampled_from(["DICT_4X4_50", "DICT_APRILTAG_16h5", "DICT_6X6_1000"]), hostile_strings
)
boards = st.one_of(
    st.builds(lambda c, r, s: f"chessboard:{c}x{r}:{s}", side, side, length),
    st.builds(lambda c, r, s, m, d: f"charuco:{c}x{r}:{s}:{m}:{d}", side, side, length, length, dictionary),
    hostile_strings,
)


@settings(FAST, max_examples=17 * SCALE)
@given(board=boards)
def test_fuzz_boards(tmp_path_factory, board):
    folder = tmp_path_factory.mktemp("board")
    cli = Cli()
    check(cli("markers", "board", board, "-o", folder / "board.png", "--dpi", 72, "-q"))
    # one shipped view: every board is refused (too few views), after looking for it when it is valid
    photo = EXAMPLES / "calib" / "view_0.jpg"
    result = cli("calibrate", photo, "--board", board, "--min-views", 3, "-o", folder / "camera.yaml", "-q")
    check(result)
    assert result.exit_code == 2 and not (folder / "camera.yaml").exists()
    TRIED["boards"] += 1


@settings(FAST, max_examples=20 * SCALE)
@given(changes=mutations)
def test_fuzz_camera_files(tmp_path_factory, changes):
    document = yaml.safe_load((EXAMPLES / "camera.yaml").read_text())
    for path, value in changes:
        document = mutate(document, path, value)
    camera = write(tmp_path_factory, "camera.yaml", yaml.safe_dump(document))
    out = camera.parent / "scene.json"
    check(Cli()("capture", EXAMPLES / "photo.jpg", "-c", camera, "--markers", CATALOG, "-o", out, "-q"))
    TRIED["camera files"] += 1
