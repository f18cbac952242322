"""Placement requests: structured (relation, target, references) or a spoken-style command, one or a batch."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from sceneman_cli.errors import ExitStatus, InputError, SceneManError
from sceneman_cli.placement.options import (
    DEFAULT_SAMPLES,
    MAX_SAMPLES,
    FeasibilityParams,
    request_form_problem,
)
from sceneman_cli.placement.placer import Placement, place
from sceneman_cli.relations.modelfile import RelationModels
from sceneman_cli.scene.model import Scene


@dataclass(frozen=True)
class PlaceOptions:
    samples: int = DEFAULT_SAMPLES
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
    entities: list | None = None,
    also: list[tuple[str, list[str]]] = (),
) -> tuple[Placement, dict]:
    """Place from either a structured request or a command (parsed and grounded by ``parser``).

    Returns the placement and its JSON output; a command's output adds the command, its phrases, the
    grounding and any ambiguity. ``also`` adds relations of a structured request, as a compound command's
    further relation phrases do ("put the cup left of the plate and close to the bowl").
    """
    extra: dict = {}
    if command is not None and also:
        raise InputError("further relations (--also) go with a structured request, not a command")
    if command is not None:
        parsed = parser.parse(command, scene, entities=entities, seed=options.seed)
        grounding = parsed.grounding
        relation, target = grounding.relation.id, grounding.target.id
        references = [r.id for r in grounding.references]
        also = [(clause.id, [r.id for r in refs]) for clause, refs in grounding.also]
        extra = {k: v for k, v in parsed.to_dict().items() if k != "entities"}
    result = place(
        scene, relation, target, list(references), models, samples=options.samples, seed=options.seed,
        params=options.params, check_all=options.check_all, model_source=model_source, also=also,
    )  # fmt: skip
    return result, {**result.to_dict(), **extra, "model": model_source, "seed": options.seed}


def parse_also(text: str) -> tuple[str, list[str]]:
    """``RELATION:REF[,REF...]`` (``--also``) as (relation, references)."""
    relation, _, refs = text.partition(":")
    references = [r.strip() for r in refs.split(",") if r.strip()]
    if not relation.strip() or not references:
        raise InputError(f"--also: expected RELATION:REF[,REF...], e.g. close_to:bowl (got {text!r})")
    return relation.strip(), references


class RelationRequest(BaseModel):
    """One (relation, references) of a compound batch line."""

    model_config = ConfigDict(extra="forbid")
    relation: str = Field(min_length=1)
    references: list[str] = Field(min_length=1)


class BatchQuery(BaseModel):
    """One line of a ``--batch`` file: a scene and either a command or a structured request."""

    model_config = ConfigDict(extra="forbid")
    scene: str = Field(min_length=1)
    command: str | None = None
    relation: str | None = None
    target: str | None = None
    references: list[str] | None = None
    # a compound request: relations[0] as "relation"/"references", the rest fulfilled too
    relations: list[RelationRequest] | None = Field(default=None, min_length=1, max_length=8)
    samples: int | None = Field(default=None, ge=1, le=MAX_SAMPLES)
    seed: int | None = Field(default=None, ge=0)

    @model_validator(mode="after")
    def _one_form(self) -> BatchQuery:
        if self.relations is not None:
            if self.command is not None or self.relation is not None or self.references is not None:
                raise ValueError('"relations" replaces "relation" and "references" (and takes no "command")')
            first = self.relations[0]
            self.relation, self.references = first.relation, list(first.references)
        names = ('"command"', '"relation"', '"target"', '"references"')
        problem = request_form_problem(self.command, self.relation, self.target, self.references, names)
        if problem:
            raise ValueError(problem)
        return self


BATCH_BLOCK = 256  # lines validated, and their commands run through the NER together (nlp.pipe)


def run_batch(
    path: Path,
    models: RelationModels,
    options: PlaceOptions,
    parser_factory: Callable[[], object],
    model_source: str,
    jobs: int = 1,
    scheduler: str | None = None,
) -> Iterator[tuple[int, dict]]:
    """Answer the lines of a JSONL file of :class:`BatchQuery` (``-``: stdin), one output per line.

    Yields (exit status, output) per line; a failed line yields ``{"line", "error", "status"}`` and the
    batch goes on. Relative scene paths are resolved against the batch file's folder (the working
    directory for stdin); each scene (until its file changes) and the NER model load once, and every
    query on a scene shares its geometry. Commands go through the NER in blocks (``nlp.pipe``). A
    line's ``seed`` (default: the command line's) fixes its placement and its grounding ties alike; its
    ``samples`` its K.

    With ``jobs`` > 1 or a dask ``scheduler`` address, each block is a task for a local worker process or
    the cluster (loading the scenes it names, and the NER once per worker); the outputs still come in line
    order, the same as here.
    """
    from sceneman_cli.fileio import STDIN, display_name, read_text

    base = Path.cwd() if str(path) == STDIN else path.parent.resolve()  # the same on every worker
    lines = [(n, line) for n, line in enumerate(read_text(path).splitlines(), start=1) if line.strip()]
    blocks = [lines[start : start + BATCH_BLOCK] for start in range(0, len(lines), BATCH_BLOCK)]
    shared = (display_name(path), base, models, options)
    if jobs == 1 and scheduler is None:
        scenes: dict[tuple, Scene] = {}  # by (path, size, modification time)
        state = {"parser": None}
        for block in blocks:
            yield from _answer_block(block, *shared, parser_factory, model_source, scenes, state)
        return
    from joblib import delayed

    from sceneman_cli.parallel import OncePerProcess, run_tasks

    parser = OncePerProcess(parser_factory)
    tasks = [delayed(_answered_block)(block, *shared, parser, model_source) for block in blocks]
    for answers in run_tasks(tasks, jobs, scheduler):
        yield from answers


def _answer_block(block, name, base, models, options, parser_factory, model_source, scenes, state):
    """The answers to one block of (line number, text), the scenes and the parser kept for the next."""
    queries = [_read_query(number, line, name) for number, line in block]
    commands = [q.command for _, q in queries if isinstance(q, BatchQuery) and q.command is not None]
    entities = iter([])
    if commands:
        if state["parser"] is None:
            try:
                state["parser"] = parser_factory()
            except SceneManError as exc:
                queries = [
                    (n, exc if isinstance(q, BatchQuery) and q.command is not None else q) for n, q in queries
                ]
        if state["parser"] is not None:
            entities = iter(_entities(state["parser"], commands))
    for number, query in queries:
        ents = next(entities) if isinstance(query, BatchQuery) and query.command is not None else None
        yield _answer(number, query, ents, base, scenes, models, options, state["parser"], model_source)


def _answered_block(block, name, base, models, options, parser_factory, model_source) -> list:
    """:func:`_answer_block` as one task on a worker: its own scenes, the worker's parser."""
    return list(
        _answer_block(block, name, base, models, options, parser_factory, model_source, {}, {"parser": None})
    )


def _read_query(number: int, line: str, name: str):
    from sceneman_cli.fileio import parse_json
    from sceneman_cli.validation import problems_from

    source = f"{name}:{number}"
    try:
        try:
            return number, BatchQuery.model_validate(parse_json(line, source))
        except ValidationError as exc:
            raise InputError(*problems_from(exc, source)) from None
    except SceneManError as exc:
        return number, exc


def _entities(parser, commands: list[str]) -> list:
    """The NER entities of valid commands in one ``nlp.pipe`` run (None for a command it refuses)."""
    from sceneman_cli.language.pipeline import check_command

    valid = []
    for command in commands:
        try:
            check_command(command)
            valid.append(command)
        except InputError:
            pass
    found = iter(parser.entities(valid))
    return [next(found) if command in valid else None for command in commands]


def _cached_scene(scenes: dict, path: Path) -> Scene:
    """The scene at ``path``, loaded again only when the file changed (its size or modification time);
    the most recently used MAX_CACHED_SCENES stay loaded, and with them their geometry."""
    import os

    from sceneman_cli.placement.feasibility import MAX_CACHED_SCENES
    from sceneman_cli.scene import load_scene

    try:
        info = os.stat(path)
        key = (path, info.st_size, info.st_mtime_ns)
    except OSError:  # load_scene names the missing file
        key = (path, None, None)
    if key in scenes:
        scenes[key] = scenes.pop(key)  # most recently used last
    else:
        if len(scenes) >= MAX_CACHED_SCENES:
            scenes.pop(next(iter(scenes)))
        scenes[key] = load_scene(path)
    return scenes[key]


def _answer(number, query, entities, base, scenes, models, options, parser, model_source):
    try:
        if isinstance(query, SceneManError):
            raise query
        scene = _cached_scene(scenes, (base / query.scene).resolve())
        seed = options.seed if query.seed is None else query.seed
        samples = options.samples if query.samples is None else query.samples
        line_options = PlaceOptions(samples, seed, options.params, options.check_all)
        _, output = place_request(
            scene, models, line_options, query.relation, query.target, query.references,
            command=query.command, parser=parser, model_source=model_source, entities=entities,
            also=[(r.relation, list(r.references)) for r in (query.relations or [])[1:]],
        )  # fmt: skip
        return ExitStatus.OK, {"line": number, **output}
    except SceneManError as exc:
        return exc.status, {"line": number, "error": "; ".join(exc.problems), "status": int(exc.status)}
