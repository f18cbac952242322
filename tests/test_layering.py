"""The packages form layers: a module imports its own package and lower layers only, never a package of its
own layer or of a higher one, not even lazily inside a function or for type checking alone."""

from __future__ import annotations

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

# Lowest first. A component is a package or module directly under sceneman_cli/ (the package itself,
# holding the version, is "sceneman_cli"), or the `sceneman` API package. Components of one layer are
# independent of each other.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("sceneman_cli", "errors"),  # the version; the error types
    # reading and writing files; pydantic problems as one line each; the scikit-learn estimator conventions;
    # where independent tasks run (here, local processes, a dask cluster)
    ("fileio", "validation", "estimator", "parallel"),
    ("plotting",),  # matplotlib on the Agg backend, figures written atomically
    ("qsr", "relation_catalog"),  # the qualitative calculi; the placing relations (Table I and the user's)
    ("scene",),  # objects, poses, geometry and relation facts (eq. 1)
    # relation frames, distributions and fitting; scenes from a camera; scene context; spatial concepts
    ("relations", "capture", "context", "concepts"),
    ("language",),  # command templates, NER, grounding of phrases in a scene
    ("placement",),  # candidates from a relation model, feasibility, the choice; requests said or spelled out
    ("collection",),  # demonstration datasets, recording through the camera, the simulated demonstrator
    ("cli", "sceneman"),  # the command line; the Python API
    ("__main__",),  # `python -m sceneman_cli`
)
LAYER_OF = {component: rank for rank, layer in enumerate(LAYERS) for component in layer}


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def component(module: str) -> str:
    """The component of a module: ``scene`` for ``sceneman_cli.scene.model``, ``sceneman`` for the API's
    modules, ``sceneman_cli`` for the package itself."""
    parts = module.split(".")
    if parts[0] != "sceneman_cli":
        return parts[0]
    return parts[1] if len(parts) > 1 else parts[0]


def imported_modules(path: Path, module: str, root: Path) -> list[tuple[str, int]]:
    """Every project module ``path`` imports, wherever the import statement is, with its line.

    ``from package import name`` counts as importing ``package.name`` when that is a module.
    """
    found = []
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolved against the importing module's package
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module
            found.append((source, node.lineno))
            for alias in node.names:
                name = f"{source}.{alias.name}"
                as_path = root / name.replace(".", "/")
                if as_path.with_suffix(".py").is_file() or (as_path / "__init__.py").is_file():
                    found.append((name, node.lineno))
    return [(name, line) for name, line in found if name.split(".")[0] in ("sceneman_cli", "sceneman")]


def project_modules(root: Path) -> list[tuple[Path, str]]:
    paths = sorted((root / "sceneman_cli").rglob("*.py")) + sorted((root / "sceneman").rglob("*.py"))
    return [(path, module_name(path, root)) for path in paths]


def layering_violations(root: Path) -> list[str]:
    """``module:line -> imported module`` for every import of a component not below the importer's own."""
    violations = []
    for path, module in project_modules(root):
        mine = component(module)
        for imported, line in imported_modules(path, module, root):
            theirs = component(imported)
            if theirs != mine and LAYER_OF[theirs] >= LAYER_OF[mine]:
                violations.append(f"{module}:{line} -> {imported}")
    return violations


def test_every_component_has_a_layer_and_every_layer_exists():
    components = {component(module) for _, module in project_modules(REPO)}
    assert sorted(components - set(LAYER_OF)) == [], "place these in LAYERS"
    assert sorted(set(LAYER_OF) - components) == [], "LAYERS names these, which do not exist"


def test_no_module_imports_its_own_layer_or_a_higher_one():
    violations = layering_violations(REPO)
    assert not violations, "imports of a component not below the importer's:\n" + "\n".join(violations)


def _tree(root: Path, files: dict[str, str]) -> Path:
    for name in ["sceneman_cli/__init__.py", "sceneman/__init__.py", *files]:
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(files.get(name, ""))
    return root


def test_an_upward_import_inside_a_function_is_named(tmp_path):
    lazy_upward = "def choose():\n    from sceneman_cli.placement import placer\n"
    root = _tree(
        tmp_path,
        {
            "sceneman_cli/scene/model.py": lazy_upward,
            "sceneman_cli/placement/__init__.py": "",
            "sceneman_cli/placement/placer.py": "from sceneman_cli.scene.model import choose\n",
        },
    )
    assert layering_violations(root) == [
        "sceneman_cli.scene.model:2 -> sceneman_cli.placement",
        "sceneman_cli.scene.model:2 -> sceneman_cli.placement.placer",
    ]


def test_a_sibling_of_the_same_layer_is_refused_and_relative_imports_are_resolved(tmp_path):
    root = _tree(
        tmp_path,
        {
            "sceneman_cli/context/fusion.py": "from ..concepts.model import SpatialConcepts\n",
            "sceneman_cli/context/features.py": "from . import fusion\n",
            "sceneman_cli/concepts/model.py": "",
        },
    )
    assert layering_violations(root) == ["sceneman_cli.context.fusion:1 -> sceneman_cli.concepts.model"]
