"""Scene format version 1 (JSON), validated by pydantic v2 models.

Metres, agent-aligned world frame: +x to the agent's right, +y forward (away from the agent), +z up.
Orientations are unit quaternions ``[x, y, z, w]``.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Annotated, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    PositiveFloat,
    PrivateAttr,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_serializer,
)

from sceneman_cli.errors import InputError
from sceneman_cli.fileio import MAX_SCENE_BYTES, STDIN, display_name, parse_json, read_text
from sceneman_cli.relation_catalog import known_relation_id
from sceneman_cli.scene.meshfile import MAX_SIZE
from sceneman_cli.validation import raise_for

SCENE_VERSION = 1

_STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)

# Smaller primitives degenerate into meshes without faces, which the collision library cannot handle.
MIN_SIZE = 1e-4
MAX_COORDINATE = 1e4
# Names are matched against command phrases word by word; a sentence-length cap keeps that linear in
# practice (a 100 KB name took 12 s). Scenes of more objects than this are beyond what placement is
# built for (the collision checks grow with the number of objects).
MAX_NAME_LENGTH = 200
MAX_OBJECTS = 2000


def _not_degenerate(value: float) -> float:
    if value < MIN_SIZE:
        raise ValueError(f"must be at least {MIN_SIZE} m (got {value})")
    if value > MAX_SIZE:
        raise ValueError(f"must be at most {MAX_SIZE:g} m (got {value})")
    return value


def _in_workspace(value: float) -> float:
    if abs(value) > MAX_COORDINATE:
        raise ValueError(f"must be within ±{MAX_COORDINATE:g} m (got {value})")
    return value


Coordinate = Annotated[float, AfterValidator(_in_workspace)]


Size = Annotated[PositiveFloat, AfterValidator(_not_degenerate)]
Vector3 = tuple[Coordinate, Coordinate, Coordinate]
Quaternion = tuple[float, float, float, float]
RelationId = Annotated[str, AfterValidator(known_relation_id)]
Confidence = Annotated[float, Field(ge=0.0, le=1.0)]


class _OmitsUnsetOptionals(BaseModel):
    """Leaves the optional fields listed in ``_omit_when_none`` out of dumps while they are None, so files
    that do not use them are written exactly as before they existed."""

    _omit_when_none: tuple[str, ...] = ()

    @model_serializer(mode="wrap")
    def _drop_none(self, handler):
        data = handler(self)
        for key in self._omit_when_none:
            if data.get(key, 0) is None:
                del data[key]
        return data


class BoxGeometry(BaseModel):
    """A box centred on the object's position, edges along the object's axes."""

    model_config = _STRICT
    type: Literal["box"]
    size: tuple[Size, Size, Size]


class CylinderGeometry(BaseModel):
    """A cylinder whose axis is the object's z axis, centred on the object's position."""

    model_config = _STRICT
    type: Literal["cylinder"]
    radius: Size
    height: Size


class MeshGeometry(BaseModel):
    """A mesh file in any format trimesh loads; the path is relative to the scene file."""

    model_config = _STRICT
    type: Literal["mesh"]
    path: str = Field(min_length=1, pattern=r"^[^\x00]+$")


Geometry = Annotated[BoxGeometry | CylinderGeometry | MeshGeometry, Field(discriminator="type")]


class SceneObject(_OmitsUnsetOptionals):
    model_config = _STRICT
    _omit_when_none = ("classes", "posterior")
    id: str = Field(min_length=1, max_length=MAX_NAME_LENGTH, pattern=r"^\S+$")
    name: str = Field(min_length=1, max_length=MAX_NAME_LENGTH)
    position: Vector3
    orientation: Quaternion = (0.0, 0.0, 0.0, 1.0)
    geometry: Geometry
    movable: bool = True
    # A classifier's confidences over classes (``sceneman context label`` reads them) and the context
    # model's posterior over classes (it writes them, with ``name`` set to the most probable class).
    classes: dict[str, Confidence] | None = None
    posterior: dict[str, Confidence] | None = None

    @field_validator("orientation")
    @classmethod
    def _unit_quaternion(cls, q: Quaternion) -> Quaternion:
        return unit_quaternion(q)


def unit_quaternion(q: Quaternion) -> Quaternion:
    largest = max(abs(c) for c in q)
    if largest < 1e-9:
        raise ValueError(f"quaternion must be non-zero (got {list(q)})")
    scaled = [c / largest for c in q]  # scaling first keeps huge components from overflowing
    norm = math.sqrt(sum(c * c for c in scaled))
    return tuple(c / norm for c in scaled)  # type: ignore[return-value]


class CameraTransform(BaseModel):
    """Where the camera that took the scene stood, as a ROS transform (``geometry_msgs/Transform``): the
    pose of ``child_frame_id`` (the camera's optical frame, REP-103: x right, y down, z forward) in
    ``frame_id`` (the scene's frame), translation in metres and rotation as a quaternion [x, y, z, w]."""

    model_config = _STRICT
    frame_id: str = Field("world", min_length=1, max_length=MAX_NAME_LENGTH)
    child_frame_id: str = Field("camera_optical", min_length=1, max_length=MAX_NAME_LENGTH)
    translation: Vector3
    rotation: Quaternion

    @field_validator("rotation")
    @classmethod
    def _unit_rotation(cls, q: Quaternion) -> Quaternion:
        return unit_quaternion(q)


class RelationFact(_OmitsUnsetOptionals):
    """A spatial relation that holds in the scene: R_j = (sigma_j, u_j, V_j).

    Without ``calculus`` the relation is one of the placing relations; with one (``sceneman qsr
    --into-scene``) it is that calculus's relation, e.g. ``{"calculus": "rcc8", "relation": "dc"}``.
    """

    model_config = _STRICT
    _omit_when_none = ("calculus",)
    calculus: str | None = None
    relation: str = Field(min_length=1)
    subject: str
    references: list[str] = Field(min_length=1)

    @field_validator("calculus")
    @classmethod
    def _known_calculus(cls, value: str | None) -> str | None:
        from sceneman_cli.qsr import calculus_names

        if value is not None and value not in calculus_names():
            raise ValueError(f"unknown calculus {value!r}; known: {', '.join(calculus_names())}")
        return value

    @field_validator("relation")
    @classmethod
    def _known_relation(cls, value: str, info: ValidationInfo) -> str:
        return value if info.data.get("calculus") else known_relation_id(value)


class SceneContext(BaseModel):
    """Where and when a scene was recorded (KTH-3D-TOTAL desks: person, date, time of day)."""

    model_config = _STRICT
    source: str | None = None
    person: str | None = None
    date: str | None = None
    time_of_day: str | None = None
    table_size: tuple[Size, Size] | None = None


class Scene(_OmitsUnsetOptionals):
    model_config = _STRICT
    _omit_when_none = ("context", "camera")
    version: Literal[1] = SCENE_VERSION
    objects: list[SceneObject] = Field(min_length=1, max_length=MAX_OBJECTS)
    relations: list[RelationFact] = Field(default_factory=list)
    context: SceneContext | None = None
    camera: CameraTransform | None = None  # written by ``sceneman capture``

    # Folder that relative mesh paths are resolved against (the scene file's folder).
    _base_dir: Path = PrivateAttr(default_factory=Path.cwd)

    def problems(self) -> list[str]:
        """Consistency problems the field validators cannot see, as ``location: message`` lines."""
        found, seen = [], set()
        for i, obj in enumerate(self.objects):
            if obj.id in seen:
                found.append(f"objects[{i}].id: duplicate object id {obj.id!r}")
            seen.add(obj.id)
        for i, fact in enumerate(self.relations):
            for oid in [fact.subject, *fact.references]:
                if oid not in seen:
                    found.append(f"relations[{i}]: relation {fact.relation!r} names unknown object {oid!r}")
            if fact.subject in fact.references:
                found.append(f"relations[{i}]: subject {fact.subject!r} is also a reference")
        return found

    @property
    def base_dir(self) -> Path:
        return self._base_dir

    def with_base_dir(self, base_dir: Path) -> Scene:
        self._base_dir = base_dir
        return self

    def get(self, object_id: str) -> SceneObject:
        for obj in self.objects:
            if obj.id == object_id:
                return obj
        raise KeyError(object_id)

    def ids(self) -> list[str]:
        return [obj.id for obj in self.objects]

    def mesh_path(self, obj: SceneObject) -> Path:
        assert isinstance(obj.geometry, MeshGeometry)
        # realpath, not resolve(): a symlink loop must become "not found", not a RuntimeError
        return Path(os.path.realpath(self._base_dir / obj.geometry.path))

    def moved(
        self,
        object_id: str,
        position: Vector3,
        base_dir: str | Path | None = None,
        orientation: Quaternion | None = None,
    ) -> Scene:
        """A copy with one object at a new position (and orientation, when given); mesh paths are rewritten
        relative to ``base_dir``."""
        base_dir = Path(base_dir) if base_dir is not None else None
        new = self.model_copy(deep=True)
        rebase = base_dir is not None and base_dir.resolve() != self._base_dir.resolve()
        for obj in new.objects:
            if obj.id == object_id:
                obj.position = tuple(float(c) for c in position)  # type: ignore[assignment]
                if orientation is not None:
                    obj.orientation = tuple(float(c) for c in orientation)  # type: ignore[assignment]
            if rebase and isinstance(obj.geometry, MeshGeometry):
                obj.geometry.path = relative_path(self.mesh_path(obj), base_dir)  # type: ignore[arg-type]
        new._base_dir = base_dir if base_dir is not None else self._base_dir
        return new


def relative_path(path: Path, base: Path) -> str:
    """``path`` relative to the folder ``base`` (POSIX separators)."""
    try:
        return Path(os.path.relpath(path, base.resolve())).as_posix()
    except ValueError:  # different drive (Windows)
        return path.as_posix()


def scene_from_data(data: object, source: str, base_dir: Path, check_meshes: bool = True) -> Scene:
    """Validate parsed JSON as a scene; raise InputError with one line per problem.

    Field problems come first; ids, relations and mesh files are checked once the fields are valid.
    """
    try:
        scene = Scene.model_validate(data)
    except ValidationError as exc:
        raise_for(exc, source)
    scene.with_base_dir(base_dir)
    problems = [f"{source}: {problem}" for problem in scene.problems()]
    if check_meshes:
        problems += _mesh_problems(scene, source)
    if problems:
        raise InputError(*problems)
    return scene


def load_scene(path: str | Path, check_meshes: bool = True) -> Scene:
    """Load and validate a scene file (``-`` reads stdin; its mesh paths are relative to the cwd)."""
    source = display_name(path)
    data = parse_json(read_text(path, MAX_SCENE_BYTES), source)
    base_dir = Path.cwd() if str(path) == STDIN else Path(path).resolve().parent
    return scene_from_data(data, source, base_dir, check_meshes)


def _mesh_problems(scene: Scene, source: str) -> list[str]:
    from sceneman_cli.scene.meshfile import mesh_points

    problems = []
    for i, obj in enumerate(scene.objects):
        if isinstance(obj.geometry, MeshGeometry):
            try:
                mesh_points(scene.mesh_path(obj))
            except InputError as exc:
                problems.append(f"{source}: objects[{i}].geometry.path: {exc.problems[0]}")
    return problems
