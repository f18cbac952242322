"""Placement requests: structured (relation, target, references) or a spoken-style command, one or a batch."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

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
        parsed = parser.parse(command, scene, seed=options.seed)
        grounding = parsed.grounding
        relation, target = grounding.relation.id, grounding.target.id
        references = [r.id for r in grounding.references]
        extra = {k: v for k, v in parsed.to_dict().items() if k != "entities"}
    result = place(
        scene, relation, target, list(references), models, samples=options.samples, seed=options.seed,
        params=options.params, check_all=options.check_all, model_source=model_source,
    )  # fmt: skip
    return result, {**result.to_dict(), **extra, "model": model_source, "seed": options.seed}


class BatchQuery(BaseModel):
    """One line of a ``--batch`` file: a scene and either a command or a structured request."""

    model_config = ConfigDict(extra="forbid")
    scene: str = Field(min_length=1)
    command: str | None = None
    relation: str | None = None
    target: str | None = None
    references: list[str] | None = None
    seed: int | None = Field(default=None, ge=0)

    @model_validator(mode="after")
    def _one_form(self) -> BatchQuery:
        structured = [self.relation, self.target, self.references]
        if self.command is None and any(v is None for v in structured):
            raise ValueError('needs "command", or "relation", "target" and "references"')
        if self.command is not None and any(v is not None for v in structured):
            raise ValueError('give either "command" or "relation"/"target"/"references", not both')
        return self


def run_batch(
    path: Path,
    models: RelationModels,
    options: PlaceOptions,
    parser_factory: Callable[[], object],
    model_source: str,
) -> Iterator[tuple[int, dict]]:
    """Answer the lines of a JSONL file of :class:`BatchQuery`, one output per line.

    Yields (exit status, output) per line; a failed line yields ``{"line", "error", "status"}`` and the
    batch goes on. Scene paths are relative to the batch file; each scene and the NER model load once.
    A line's ``seed`` (default: the command line's) fixes its placement and its grounding ties alike.
    """
    from sceneman_cli.fileio import parse_json, read_text
    from sceneman_cli.scene import load_scene
    from sceneman_cli.validation import problems_from

    scenes: dict[Path, Scene] = {}
    parser = None
    for number, line in enumerate(read_text(path).splitlines(), start=1):
        if not line.strip():
            continue
        source = f"{path}:{number}"
        try:
            try:
                query = BatchQuery.model_validate(parse_json(line, source))
            except ValidationError as exc:
                raise InputError(*problems_from(exc, source)) from None
            scene_path = (path.parent / query.scene).resolve()
            if scene_path not in scenes:
                scenes[scene_path] = load_scene(scene_path)
            seed = options.seed if query.seed is None else query.seed
            line_options = PlaceOptions(options.samples, seed, options.params, options.check_all)
            if query.command is not None and parser is None:
                parser = parser_factory()
            _, output = place_request(
                scenes[scene_path], models, line_options, query.relation, query.target, query.references,
                command=query.command, parser=parser, model_source=model_source,
            )  # fmt: skip
            yield ExitStatus.OK, {"line": number, **output}
        except SceneManError as exc:
            yield exc.status, {"line": number, "error": "; ".join(exc.problems), "status": int(exc.status)}
