import subprocess
import sys

from sceneman_cli import __version__

HEAVY = [
    "scipy",
    "trimesh",
    "matplotlib",
    "spacy",
    "cv2",
    "fcl",
    "sklearn",
    "yaml",
    "pydantic",
    "dask",
    "distributed",
]


def test_importing_the_cli_loads_no_heavy_module():
    listing = f"' '.join(m for m in sys.modules if m.split('.')[0] in {HEAVY!r})"
    code = f"import sys, sceneman_cli.cli; print({listing})"
    loaded = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.split()
    assert loaded == []


def test_help_and_version(cli):
    result = cli("--help")
    assert result.exit_code == 0
    for command in ["ingest", "fit", "place", "simulate-demos", "gen-scenes", "validate"]:
        assert command in result.stdout
    assert cli("--version").stdout.strip() == f"sceneman {__version__}"


def test_usage_errors_exit_2(cli):
    assert cli("place").exit_code == 2
    assert cli("no-such-command").exit_code == 2


def test_module_entry_point():
    result = subprocess.run(
        [sys.executable, "-m", "sceneman_cli", "--version"], capture_output=True, text=True
    )
    assert result.returncode == 0 and result.stdout.strip() == f"sceneman {__version__}"
