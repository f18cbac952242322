"""The marker catalog (``markers.yaml``): which ArUco marker sits on which object, and the furniture.

Marker frames follow OpenCV's convention: x right and y up in the printed marker, z out of its face; a
marker's ``size`` is the side of its black square in metres. The world marker lies on the table with its top
edge away from the viewer, so its frame is the scene frame (+x right, +y forward, +z up) and its centre is
the scene's origin. An object's marker is on its top face, parallel to the table; ``offset`` is the object's
centre in the marker's frame (by default the centre of the top face: ``[0, 0, -height / 2]``). ``rests_on``
names the catalogued object it usually stands on, whose top gives its height when that object's marker
is covered (by it, typically).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    NonNegativeInt,
    PositiveFloat,
    ValidationError,
    field_validator,
)

from sceneman_cli.errors import InputError
from sceneman_cli.scene.model import Geometry, SceneObject, Vector3
from sceneman_cli.validation import raise_for

_STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)
# A marker's side in metres: below 5 mm it cannot be printed or seen; above 2 m it is millimetres meant as
# metres.
MIN_MARKER_SIZE = 0.005
MAX_MARKER_SIZE = 2.0
# How far (m) a marker may seem to overhang its object's top: measuring by hand is not more exact.
FIT_TOLERANCE = 0.001


def _marker_side(value: float) -> float:
    if value > MAX_MARKER_SIZE:
        guess = value / 1000
        advice = f"; did you mean {guess:g}?" if MIN_MARKER_SIZE <= guess <= MAX_MARKER_SIZE else ""
        raise ValueError(f"a marker's side is in metres, at most {MAX_MARKER_SIZE:g} (got {value:g}{advice})")
    if value < MIN_MARKER_SIZE:
        raise ValueError(
            f"a marker's side is in metres, at least {MIN_MARKER_SIZE:g} ({MIN_MARKER_SIZE * 1000:g} mm) "
            f"(got {value:g})"
        )
    return value


MarkerSize = Annotated[PositiveFloat, AfterValidator(_marker_side)]


def dictionary_names() -> list[str]:
    from sceneman_cli.capture import opencv

    cv2 = opencv()
    return sorted(name for name in dir(cv2.aruco) if name.startswith("DICT_"))


def get_dictionary(name: str):
    from sceneman_cli.capture import opencv

    cv2 = opencv()
    code = getattr(cv2.aruco, name, None) if name.startswith("DICT_") else None
    if code is None:
        raise ValueError(
            f"unknown ArUco dictionary {name!r}; expected one of {', '.join(dictionary_names())}"
        )
    return cv2.aruco.getPredefinedDictionary(code)


class WorldMarker(BaseModel):
    model_config = _STRICT
    marker: NonNegativeInt
    size: MarkerSize


class MarkedObject(BaseModel):
    model_config = _STRICT
    marker: NonNegativeInt
    size: MarkerSize
    id: str = Field(min_length=1, pattern=r"^\S+$")
    name: str = Field(min_length=1)
    movable: bool = True
    geometry: Geometry
    offset: Vector3 | None = None
    rests_on: str | None = Field(None, min_length=1)

    def height(self, base_dir: Path) -> float:
        """From the object's lowest point to its highest (standing upright)."""
        return sum(self._extent(base_dir))

    def centre_offset(self, base_dir: Path) -> tuple[float, float, float]:
        """The object's centre in the marker frame (the given offset, or the top face's centre)."""
        if self.offset is not None:
            return tuple(self.offset)  # type: ignore[return-value]
        return (0.0, 0.0, -self._extent(base_dir)[1])

    def bottom_below_centre(self, base_dir: Path) -> float:
        """Distance from the object's centre down to its lowest point (standing upright)."""
        return self._extent(base_dir)[0]

    def marker_height(self, base_dir: Path) -> float:
        """Height of the marker's face above the surface the object stands on."""
        return self.bottom_below_centre(base_dir) - self.centre_offset(base_dir)[2]

    def overhang_problem(self, base_dir: Path) -> str | None:
        """Why the marker's square cannot lie on the object's top face (where ``offset`` puts it), or None."""
        half = self.size / 2
        centre = -np.asarray(self.centre_offset(base_dir)[:2])  # the marker's centre in the object's frame
        where = " where its offset puts it" if self.offset is not None else ""
        marker = f"a {self.size * 1000:g} mm marker does not fit on"
        geometry = self.geometry
        if geometry.type == "cylinder":
            corners = centre + half * np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]])
            if np.max(np.linalg.norm(corners, axis=1)) <= geometry.radius + FIT_TOLERANCE:
                return None
            return f"{marker} the {geometry.radius * 2000:g} mm round top of {self.id}{where}"
        if geometry.type == "box":
            low, high = -np.asarray(geometry.size[:2]) / 2, np.asarray(geometry.size[:2]) / 2
            top = f"the {geometry.size[0] * 1000:g} x {geometry.size[1] * 1000:g} mm top of {self.id}"
        else:
            from sceneman_cli.scene.meshfile import load_mesh_file

            bounds = load_mesh_file((base_dir / geometry.path).resolve()).bounds
            low, high = np.asarray(bounds[0][:2]), np.asarray(bounds[1][:2])
            width, depth = (high - low) * 1000
            top = f"the top of {self.id} (its mesh is {width:.0f} x {depth:.0f} mm across)"
        if np.all(centre - half >= low - FIT_TOLERANCE) and np.all(centre + half <= high + FIT_TOLERANCE):
            return None
        return f"{marker} {top}{where}"

    def _extent(self, base_dir: Path) -> tuple[float, float]:
        """(below, above): how far the geometry reaches down and up from the object's centre."""
        geometry = self.geometry
        if geometry.type == "box":
            return geometry.size[2] / 2, geometry.size[2] / 2
        if geometry.type == "cylinder":
            return geometry.height / 2, geometry.height / 2
        from sceneman_cli.scene.meshfile import load_mesh_file

        bounds = load_mesh_file((base_dir / geometry.path).resolve()).bounds
        return float(-bounds[0][2]), float(bounds[1][2])


class MarkerCatalog(BaseModel):
    model_config = _STRICT
    dictionary: str
    world: WorldMarker
    objects: list[MarkedObject] = Field(default_factory=list)
    furniture: list[SceneObject] = Field(default_factory=list)

    @field_validator("dictionary")
    @classmethod
    def _known_dictionary(cls, name: str) -> str:
        get_dictionary(name)
        return name

    def problems(self) -> list[str]:
        """Consistency problems across entries, as ``location: message`` lines."""
        found = []
        size = len(get_dictionary(self.dictionary).bytesList)
        markers = {self.world.marker: "world.marker"}
        if self.world.marker >= size:
            found.append(
                f"world.marker: {self.dictionary} has markers 0..{size - 1} (got {self.world.marker})"
            )
        for i, obj in enumerate(self.objects):
            where = f"objects[{i}].marker"
            if obj.marker >= size:
                found.append(f"{where}: {self.dictionary} has markers 0..{size - 1} (got {obj.marker})")
            if obj.marker in markers:
                found.append(f"{where}: duplicate marker id {obj.marker} (also {markers[obj.marker]})")
            markers.setdefault(obj.marker, where)
        ids: dict[str, str] = {}
        entries = [(f"objects[{i}].id", o.id) for i, o in enumerate(self.objects)]
        entries += [(f"furniture[{i}].id", o.id) for i, o in enumerate(self.furniture)]
        for where, oid in entries:
            if oid in ids:
                found.append(f"{where}: duplicate object id {oid!r} (also {ids[oid]})")
            ids.setdefault(oid, where)
        objects = {o.id: o for o in self.objects}
        for i, obj in enumerate(self.objects):
            where = f"objects[{i}].rests_on"
            if obj.rests_on is None:
                continue
            if obj.rests_on not in objects:
                found.append(f"{where}: no object {obj.rests_on!r} in objects (ids: {', '.join(objects)})")
                continue
            chain, below = [obj.id], obj.rests_on
            while below is not None and below not in chain and below in objects:
                chain.append(below)
                below = objects[below].rests_on
            if below in chain:
                found.append(f"{where}: {' on '.join([*chain, below])}: objects cannot rest on each other")
        return found

    def resting_chain(self, oid: str) -> list[MarkedObject]:
        """The objects below ``oid`` by ``rests_on``, nearest first (``problems`` has ruled out cycles)."""
        objects = {o.id: o for o in self.objects}
        chain, below = [], objects[oid].rests_on
        while below is not None:
            chain.append(objects[below])
            below = objects[below].rests_on
        return chain

    def by_marker(self) -> dict[int, MarkedObject]:
        return {obj.marker: obj for obj in self.objects}


def catalog_from_data(data: object, source: str) -> MarkerCatalog:
    try:
        catalog = MarkerCatalog.model_validate(data)
    except ValidationError as exc:
        raise_for(exc, source)
    problems = catalog.problems()
    if problems:
        raise InputError(*(f"{source}: {p}" for p in problems))
    return catalog


def load_catalog(path: str | Path) -> tuple[MarkerCatalog, Path]:
    """Read and check a marker catalog; returns it with the folder its mesh paths are relative to."""
    from sceneman_cli.fileio import display_name, load_yaml

    source = display_name(path)
    catalog = catalog_from_data(load_yaml(path), source)
    base_dir = Path.cwd() if str(path) == "-" else Path(path).resolve().parent
    problems = []
    for i, obj in enumerate(catalog.objects):
        try:
            obj.marker_height(base_dir)
        except InputError as exc:
            raise InputError(f"{source}: objects[{i}].geometry.path: {exc.problems[0]}") from None
        overhang = obj.overhang_problem(base_dir)
        if overhang:
            problems.append(
                f"{source}: objects[{i}].size: {overhang}; a marker lies flat on its object's top"
            )
    if problems:
        raise InputError(*problems)
    return catalog, base_dir
