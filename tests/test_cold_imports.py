"""A structured `place` imports nothing it does not use: no spaCy (nor requests through it), no
scipy.stats (the density is plain numpy)."""

import json
import subprocess
import sys

from .conftest import SHIPPED_SCENE

PROBE = """
import sys
from typer.testing import CliRunner
from sceneman_cli.cli import app
result = CliRunner().invoke(app, ["place", sys.argv[1], "-r", "left", "-t", "apple_tea", "--ref", "mint_tea"])
assert result.exit_code == 0, result.output
heavy = [m for m in sys.modules if m.split(".")[0] in ("spacy", "requests") or m.startswith("scipy.stats")]
print(sorted(heavy))
"""


def test_structured_place_imports_neither_spacy_nor_scipy_stats():
    out = subprocess.run([sys.executable, "-c", PROBE, str(SHIPPED_SCENE)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.strip().replace("'", '"')) == []


LIGHT_PROBE = """
import sys
from typer.testing import CliRunner
from sceneman_cli.cli import app
scene, trace = sys.argv[1:]
for args in (["--help"], ["validate", scene], ["qsr", trace, "-c", "tpcc", "-c", "rcc8", "-c", "cardir"],
             ["place", scene, "-r", "left", "-t", "apple_tea", "--ref", "mint_tea"]):
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, (args, result.output)
print(sorted({m.split(".")[0] for m in sys.modules} & {"scipy", "trimesh", "sklearn", "spacy", "matplotlib"}))
"""


def test_help_validate_qsr_and_structured_place_import_no_heavy_library():
    """Boxes and cylinders need no mesh library, nor do the plain OBJ meshes of the shipped scene (their
    surfaces are not near the candidates), the density no scipy: none of them is imported."""
    trace = SHIPPED_SCENE.parents[2] / "examples" / "trace.csv"
    out = subprocess.run(
        [sys.executable, "-c", LIGHT_PROBE, str(SHIPPED_SCENE), str(trace)], capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.strip().replace("'", '"')) == []
