"""Placement requests: structured (relation, target, references) or a spoken-style command, one or a batch."""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from sceneman_cli.errors import ExitStatus, InputError, SceneManError
from sceneman_cli.placement.feasibility import FeasibilityParams
from sceneman_cli.placement.placer import Placement, place
from sceneman_cli.relations.modelfile import RelationModels
from sceneman_cli.scene.model import Scene


@dataclass(frozen=True)
class PlaceOptions:
    samples: int = 1000
    seed: int = 0
    params: FeasibilityParams = field(default_factory=FeasibilityParams)
    check_all: bool = False


def place_request(
    scene: Scene,
    models: RelationModels,
    options: PlaceOptions,
    relation: str | None = None,
    target: str | None = None,
    references: list[str] | None = None,
    command: str | None = None,
    parser=None,
    model_source: str = "model",
) -> tuple[Placement, dict]:
    """Place from either a structured request or a command (parsed and grounded by ``parser``).

    Returns the placement and its JSON output; a command's output adds the command, its phrases, the
    grounding and any ambiguity.
    """
    extra: dict = {}
    if command is not None:
        parsed = parser.parse(command, scene)
        grounding = parsed.grounding
        relation, target = grounding.relation.id, grounding.target.id
        references = [r.id for r in grounding.references]
        extra = {k: v for k, v in parsed.to_dict().items() if k != "entities"}
    result = place(
        scene, relation, target, list(references), models, samples=options.samples, seed=options.seed,
        params=options.params, check_all=options.check_all, model_source=model_source,
    )  # fmt: skip
    return result, {**result.to_dict(), **extra, "model": model_source, "seed": options.seed}


def run_batch(
    path: Path,
    models: RelationModels,
    options: PlaceOptions,
    parser_factory: Callable[[], object],
    model_source: str,
) -> Iterator[tuple[int, dict]]:
    """Answer ``{"scene", "command"}`` lines (or structured ``relation``/``target``/``references``).

    Yields (exit status, output) per line; a failed line yields ``{"line", "error", "status"}`` and the
    batch goes on. Scene paths are relative to the batch file; each scene and the NER model load once.
    """
    from sceneman_cli.fileio import read_text
    from sceneman_cli.scene import load_scene

    scenes: dict[Path, Scene] = {}
    parser = None
    for number, line in enumerate(read_text(path).splitlines(), start=1):
        if not line.strip():
            continue
        try:
            try:
                query = json.loads(line)
            except json.JSONDecodeError as exc:
                raise InputError(f"{path}:{number}: invalid JSON: {exc.msg}") from None
            if not isinstance(query, dict) or "scene" not in query:
                raise InputError(f'{path}:{number}: expected {{"scene": ..., "command": ...}}')
            scene_path = (path.parent / str(query["scene"])).resolve()
            if scene_path not in scenes:
                scenes[scene_path] = load_scene(scene_path)
            line_options = PlaceOptions(options.samples, int(query.get("seed", options.seed)), options.params,
                                        options.check_all)  # fmt: skip
            if "command" in query:
                if parser is None:
                    parser = parser_factory()
                command = str(query["command"])
                _, output = place_request(
                    scenes[scene_path],
                    models,
                    line_options,
                    command=command,
                    parser=parser,
                    model_source=model_source,
                )
            else:
                missing = [k for k in ("relation", "target", "references") if k not in query]
                if missing:
                    raise InputError(f'{path}:{number}: needs "command" or {", ".join(missing)}')
                _, output = place_request(
                    scenes[scene_path], models, line_options, query["relation"], query["target"],
                    list(query["references"]), model_source=model_source,
                )  # fmt: skip
            yield ExitStatus.OK, {"line": number, **output}
        except SceneManError as exc:
            yield exc.status, {"line": number, "error": "; ".join(exc.problems), "status": int(exc.status)}
