"""Camera intrinsics in the ROS ``camera_info`` YAML that ROS's camera_calibration writes.

Only the pinhole part is used (``camera_matrix`` and ``distortion_coefficients``); the rectification and
projection matrices are written for compatibility (identity and ``[K | 0]``, a monocular camera).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, PositiveInt, ValidationError, model_validator

from sceneman_cli.capture.photos import MAX_PHOTO_PIXELS
from sceneman_cli.errors import InputError
from sceneman_cli.validation import raise_for

# Distortion models and their coefficient counts (OpenCV accepts 4, 5, 8, 12 or 14 coefficients).
DISTORTION_LENGTHS = {"plumb_bob": (4, 5), "rational_polynomial": (8, 12, 14)}
MAX_FOCAL_PX = 1e6  # pixels: a field of view of a thousandth of a degree across a 1920 px image


class _Matrix(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    rows: PositiveInt
    cols: PositiveInt
    data: list[float]

    @model_validator(mode="after")
    def _shape(self) -> _Matrix:
        if len(self.data) != self.rows * self.cols:
            raise ValueError(f"data has {len(self.data)} numbers, rows x cols is {self.rows * self.cols}")
        return self


class _CameraInfoFile(BaseModel):
    # extra fields (e.g. a future ROS key) are allowed: the file belongs to the ROS ecosystem
    model_config = ConfigDict(extra="allow", allow_inf_nan=False)
    image_width: PositiveInt
    image_height: PositiveInt
    camera_name: str = "camera"
    camera_matrix: _Matrix
    distortion_model: Literal["plumb_bob", "rational_polynomial"] = "plumb_bob"
    distortion_coefficients: _Matrix = Field(default_factory=lambda: _Matrix(rows=1, cols=5, data=[0.0] * 5))


@dataclass(frozen=True)
class Camera:
    """A calibrated pinhole camera: 3x3 matrix ``K``, distortion coefficients and image size."""

    matrix: np.ndarray
    distortion: np.ndarray
    width: int
    height: int
    name: str = "camera"

    @property
    def focal(self) -> tuple[float, float]:
        return float(self.matrix[0, 0]), float(self.matrix[1, 1])

    def check_image(self, shape: tuple[int, ...], source: str) -> None:
        height, width = shape[:2]
        if (width, height) != (self.width, self.height):
            raise InputError(
                f"{source}: image is {width}x{height} but the camera was calibrated at "
                f"{self.width}x{self.height}; use images of the calibrated size (or recalibrate)"
            )

    def to_yaml(self) -> str:
        import yaml

        def block(rows: int, cols: int, values) -> dict:
            return {"rows": rows, "cols": cols, "data": [float(v) for v in np.ravel(values)]}

        projection = np.hstack([self.matrix, np.zeros((3, 1))])
        data = {
            "image_width": int(self.width),
            "image_height": int(self.height),
            "camera_name": self.name,
            "camera_matrix": block(3, 3, self.matrix),
            "distortion_model": "plumb_bob" if self.distortion.size <= 5 else "rational_polynomial",
            "distortion_coefficients": block(1, self.distortion.size, self.distortion),
            "rectification_matrix": block(3, 3, np.eye(3)),
            "projection_matrix": block(3, 4, projection),
        }
        return yaml.safe_dump(data, sort_keys=False, default_flow_style=None)


def _check_matrix(matrix: np.ndarray, width: int, height: int, source: str) -> None:
    """A pinhole camera matrix: positive focal lengths of at most MAX_FOCAL_PX, the principal point in the
    image, the last row [0, 0, 1]."""
    fx, fy, cx, cy = matrix[0, 0], matrix[1, 1], matrix[0, 2], matrix[1, 2]
    if not (0 < fx <= MAX_FOCAL_PX and 0 < fy <= MAX_FOCAL_PX):
        raise InputError(
            f"{source}: camera_matrix: focal lengths must be > 0 and at most {MAX_FOCAL_PX:g} pixels (got "
            f"fx={fx:g}, fy={fy:g}); expected [fx, 0, cx, 0, fy, cy, 0, 0, 1]"
        )
    if not (0 <= cx <= width and 0 <= cy <= height):
        raise InputError(
            f"{source}: camera_matrix: the principal point ({cx:g}, {cy:g}) is outside the "
            f"{width}x{height} image; expected [fx, 0, cx, 0, fy, cy, 0, 0, 1]"
        )
    if not np.allclose(matrix[2], [0, 0, 1]):
        raise InputError(f"{source}: camera_matrix: last row must be [0, 0, 1] (got {matrix[2].tolist()})")
    if abs(np.linalg.det(matrix)) < 1e-9 or np.linalg.cond(matrix) > 1e12:
        raise InputError(
            f"{source}: camera_matrix: not an invertible camera matrix (fx={fx:g}, fy={fy:g}, "
            f"det={np.linalg.det(matrix):g}); expected [fx, 0, cx, 0, fy, cy, 0, 0, 1] with fx, fy > 0"
        )


def camera_from_data(data: object, source: str) -> Camera:
    try:
        info = _CameraInfoFile.model_validate(data)
    except ValidationError as exc:
        raise_for(exc, source)
    k = info.camera_matrix
    if (k.rows, k.cols) != (3, 3):
        raise InputError(f"{source}: camera_matrix: must be 3x3 (got {k.rows}x{k.cols})")
    width, height = info.image_width, info.image_height
    if width * height > MAX_PHOTO_PIXELS:
        raise InputError(
            f"{source}: image_width x image_height: {width}x{height} is more than the "
            f"{MAX_PHOTO_PIXELS / 1e6:g} megapixels a photo may have"
        )
    matrix = np.array(k.data, dtype=float).reshape(3, 3)
    _check_matrix(matrix, width, height, source)
    dist = info.distortion_coefficients
    allowed = DISTORTION_LENGTHS[info.distortion_model]
    if dist.rows != 1 or len(dist.data) not in allowed:
        raise InputError(
            f"{source}: distortion_coefficients: {info.distortion_model} needs 1 row of "
            f"{' or '.join(map(str, allowed))} numbers (got {dist.rows}x{dist.cols})"
        )
    return Camera(matrix, np.array(dist.data, dtype=float), width, height, info.camera_name)


def load_camera(path: str | Path) -> Camera:
    """Read a ROS camera_info YAML; errors name the file and the field."""
    from sceneman_cli.fileio import display_name, load_yaml

    return camera_from_data(load_yaml(path), display_name(path))


def save_camera(camera: Camera, path: str | Path) -> None:
    from sceneman_cli.fileio import write_atomic

    write_atomic(path, camera.to_yaml())
