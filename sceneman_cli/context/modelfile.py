"""The context model file: both models in one JSON document (numbers and strings only, no pickle)."""

from __future__ import annotations

import json
from pathlib import Path

from sceneman_cli.context.metric import MetricContextModel
from sceneman_cli.context.qualitative import QualitativeContextModel
from sceneman_cli.errors import InputError
from sceneman_cli.fileio import parse_json, read_text, write_atomic

MODEL_KIND = "sceneman.context"
MODEL_VERSION = 1


def save_models(
    path: str | Path, metric: MetricContextModel, qualitative: QualitativeContextModel, provenance: dict
):
    document = {
        "kind": MODEL_KIND,
        "version": MODEL_VERSION,
        "classes": metric.classes_,
        "provenance": provenance,
        "metric": metric.to_dict(),
        "qualitative": qualitative.to_dict(),
    }
    write_atomic(path, json.dumps(document, separators=(",", ":")) + "\n")


def load_models(path: str | Path, random_state=None) -> tuple[MetricContextModel, QualitativeContextModel]:
    data = parse_json(read_text(path), str(path))
    if not isinstance(data, dict) or data.get("kind") != MODEL_KIND:
        raise InputError(f"{path}: not a sceneman context model (expected kind {MODEL_KIND!r})")
    if data.get("version") != MODEL_VERSION:
        raise InputError(f"{path}: context model version {data.get('version')!r}, expected {MODEL_VERSION}")
    try:
        classes = [str(c) for c in data["classes"]]
        metric = MetricContextModel.from_dict(data["metric"], classes)
        qualitative = QualitativeContextModel.from_dict(data["qualitative"], classes, random_state)
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise InputError(f"{path}: damaged context model ({type(exc).__name__}: {exc})") from None
    return metric, qualitative
