"""Export the JSON Schema of the scene format (``python -m sceneman_cli.scene.schema``)."""

from __future__ import annotations

import json

from sceneman_cli.scene.model import Scene

SCHEMA_ID = "https://sceneman.invalid/schemas/scene.schema.json"


def scene_json_schema() -> dict:
    schema = Scene.model_json_schema()
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "$id": SCHEMA_ID, **schema}


def scene_json_schema_text() -> str:
    return json.dumps(scene_json_schema(), indent=2, sort_keys=True) + "\n"


if __name__ == "__main__":
    print(scene_json_schema_text(), end="")
