"""sceneman's Python API: load a scene, place an object by a command or a relation, look at the result.

>>> import sceneman
>>> scene = sceneman.load_scene("examples/scene.json")
>>> result = sceneman.place(scene, "put the apple tea left of the mint tea", seed=0)
>>> result.position            # numpy array (x, y, z) in metres
>>> result.to_dict()           # what `sceneman place` prints
>>> new_scene = result.moved_scene()

or spelled out: ``sceneman.place(scene, relation="left", target="apple_tea", references=["mint_tea"])``.

Bad input raises :class:`InputError` (``.problems`` holds one line per problem), a job that cannot be
done (no feasible position, nothing to ground, an ambiguity with ``strict=True``) raises
:class:`JobFailed`; both are :class:`SceneManError`. Importing this module is cheap: numpy, scipy,
trimesh and spaCy load on first use.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sceneman_cli import __version__
from sceneman_cli.errors import InputError, JobFailed, SceneManError

if TYPE_CHECKING:
    import numpy as np

    from sceneman_cli.relations.modelfile import RelationModels
    from sceneman_cli.scene.model import Scene

# Classes loaded on first access (``sceneman.CylindricalDistribution``), so that importing stays cheap.
_LAZY = {
    "CylindricalDistribution": "sceneman_cli.relations.cylindrical",
    "RelationModels": "sceneman_cli.relations.modelfile",
    "Scene": "sceneman_cli.scene.model",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'sceneman' has no attribute {name!r}")


__all__ = [
    "CylindricalDistribution",
    "InputError",
    "JobFailed",
    "PlacementResult",
    "RelationModels",
    "Scene",
    "SceneManError",
    "__version__",
    "fit",
    "load_models",
    "load_scene",
    "parse",
    "place",
]


def load_scene(path: str | Path) -> Scene:
    """Load and validate a scene JSON file (format version 1); mesh paths are relative to the file."""
    from sceneman_cli.scene import load_scene as _load

    return _load(path)


def load_models(path: str | Path | list[str | Path] | None = None) -> RelationModels:
    """Load relation models (a YAML file written by ``sceneman fit``, or a list of them used together; a
    relation fitted in two is an error); ``None`` loads the shipped default.

    The result maps relation ids to fitted :class:`CylindricalDistribution` objects
    (``models.distributions["left"]``) and keeps the file's ``provenance``.
    """
    from sceneman_cli.relations.modelfile import RelationModels, default_model_path

    if path is None:
        return RelationModels.load(default_model_path())
    return RelationModels.load_all(path if isinstance(path, list | tuple) else [path])


def fit(dataset: str | Path, min_std: float = 0.02, kappa_max: float = 100.0) -> RelationModels:
    """Fit one cylindrical distribution per relation of a JSONL dataset (``sceneman ingest`` writes one).

    ``min_std`` (from 1e-4 to 100, in relation units) and ``kappa_max`` (> 0, at most 1e4) are checked as
    ``sceneman fit --min-std/--kappa-max`` checks them (an :class:`InputError`, also a ValueError).
    ``models.save(path)`` writes the YAML that :func:`load_models` and ``sceneman place --model`` read.
    """
    from sceneman_cli.collection.dataset import dataset_sha256, read_dataset
    from sceneman_cli.relations.fitting import RelationFitter
    from sceneman_cli.relations.modelfile import provenance_for

    fitter = RelationFitter(min_std, kappa_max)
    fitter.check_params()  # before the dataset is read
    records = read_dataset(dataset)
    if not records:
        raise InputError(f"{dataset}: no demonstrations to fit")
    provenance = provenance_for(dataset, dataset_sha256(Path(dataset)), len(records))
    return fitter.fit(records).models(provenance)


def _parser(ner: str | Path | None = None, templates: str | Path | None = None):
    """The command parser for these folders, built once per set of known relations."""
    from sceneman_cli.relation_catalog import RELATIONS

    known = tuple(sorted((rid, spec) for rid, spec in RELATIONS.items() if spec.user_defined))
    return _cached_parser(
        None if ner is None else str(ner), None if templates is None else str(templates), known
    )


@functools.lru_cache(maxsize=4)
def _cached_parser(ner: str | None, templates: str | None, known_relations: tuple):
    from sceneman_cli.language.pipeline import CommandParser

    return CommandParser(Path(ner) if ner else None, Path(templates) if templates else None)


def parse(
    command: str,
    scene: Scene | str | Path | None = None,
    ner: str | Path | None = None,
    seed: int = 0,
    templates: str | Path | None = None,
) -> dict:
    """The phrases of ``command`` and, given a scene, their grounding (what ``sceneman parse`` prints).

    The NER model (``ner``: a folder, default the shipped one) is loaded once and reused; ``templates``
    is a template folder whose relation phrases ground the relation (default the shipped one).
    """
    if scene is not None and not _is_scene(scene):
        scene = load_scene(scene)
    return _parser(ner, templates).parse(command, scene, seed=seed).to_dict()


def _is_scene(value: Any) -> bool:
    from sceneman_cli.scene.model import Scene

    return isinstance(value, Scene)


class PlacementResult:
    """Where the target goes: ``position`` (x, y, z in metres), ``orientation`` (kept), and how it was found.

    ``to_dict()`` is the JSON that ``sceneman place`` prints; ``moved_scene()`` the scene with the target
    at its new position; ``placement`` the full candidate set (coordinates, densities, verdicts).
    """

    def __init__(self, scene: Scene, placement, output: dict):
        self.scene = scene
        self.placement = placement
        self._output = output

    @property
    def position(self) -> np.ndarray:
        return self.placement.position.copy()

    @property
    def orientation(self) -> tuple[float, float, float, float]:
        return tuple(self.placement.orientation)

    @property
    def relation(self) -> str:
        return self.placement.relation

    @property
    def target(self) -> str:
        return self.placement.target

    @property
    def references(self) -> list[str]:
        return list(self.placement.references)

    @property
    def ambiguous(self) -> dict[str, list[str]]:
        """Every tied grounding (role -> candidate ids); empty for a structured request."""
        return dict(self._output.get("ambiguous") or {})

    def to_dict(self) -> dict:
        import copy

        return copy.deepcopy(self._output)

    def moved_scene(self, base_dir: str | Path | None = None) -> Scene:
        """The scene with the target at :attr:`position` and :attr:`orientation` (turned about the vertical
        when that was needed to fit); mesh paths are made relative to ``base_dir``."""
        return self.scene.moved(self.target, self.position, base_dir, self.orientation)

    def __repr__(self) -> str:
        x, y, z = (float(v) for v in self.placement.position)
        refs = ", ".join(self.references)
        return f"PlacementResult({self.relation} {self.target} -> [{refs}] at ({x:.3f}, {y:.3f}, {z:.3f}))"


def place(
    scene: Scene | str | Path,
    command: str | None = None,
    *,
    relation: str | None = None,
    target: str | None = None,
    references: list[str] | None = None,
    also: list[tuple[str, list[str]]] | None = None,
    models: RelationModels | str | Path | list[str | Path] | None = None,
    samples: int | None = None,
    seed: int = 0,
    clearance: float | None = None,
    settle_tolerance: float | None = None,
    stability_margin: float | None = None,
    min_support: float | None = None,
    ner: str | Path | None = None,
    templates: str | Path | None = None,
    strict: bool = False,
) -> PlacementResult:
    """A collision-free, stable position for a target fulfilling a relation (Sec. V-C of the paper).

    Give a ``command`` ("put the tea left of the milk"), parsed by the NER model and grounded in the
    scene, or ``relation``, ``target`` and ``references`` (object ids). ``models`` is a loaded model set,
    a YAML path, a list of them (used together; a relation in one only), or ``None`` for the shipped one.
    ``also`` lists further (relation, references) the target must fulfil too (a compound request: "left
    of the plate and close to the bowl"). The same ``seed`` gives the same position. With ``strict=True``
    an ambiguous grounding raises :class:`JobFailed` instead of picking a candidate.
    ``samples`` (the number of candidates) and the feasibility options (``clearance``,
    ``settle_tolerance``, ``stability_margin``, ``min_support``, in metres but the last, a share of the
    footprint) default, when ``None``, to what ``sceneman place`` uses (see ``sceneman place -h``).
    """
    from sceneman_cli.placement.options import DEFAULT_SAMPLES, FeasibilityParams, request_form_problem
    from sceneman_cli.placement.requests import PlaceOptions, place_request
    from sceneman_cli.relations.modelfile import RelationModels

    problem = request_form_problem(
        command, relation, target, references, ("a command", "relation", "target", "references")
    )
    if problem:
        raise InputError(problem)
    if isinstance(references, str):
        references = [references]
    if not _is_scene(scene):
        scene = load_scene(scene)
    if not isinstance(models, RelationModels):
        models = load_models(models)
    chosen = {"clearance": clearance, "settle_tolerance": settle_tolerance,
              "stability_margin": stability_margin, "min_support": min_support}  # fmt: skip
    params = FeasibilityParams(**{name: value for name, value in chosen.items() if value is not None})
    options = PlaceOptions(DEFAULT_SAMPLES if samples is None else samples, seed, params)
    parser = _parser(ner, templates) if command is not None else None
    if strict and command is not None:
        from sceneman_cli.language.ambiguity import ambiguities

        found = ambiguities(parser.parse(command, scene, seed=seed).to_dict())
        if found:
            raise JobFailed(*(a.describe() for a in found))
    result, output = place_request(
        scene,
        models,
        options,
        relation,
        target,
        references,
        command=command,
        parser=parser,
        also=[(rid, [refs] if isinstance(refs, str) else list(refs)) for rid, refs in also or []],
    )
    return PlacementResult(scene, result, output)
