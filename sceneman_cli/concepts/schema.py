"""Export the JSON Schema of the step format (``python -m sceneman_cli.concepts.schema``)."""

from __future__ import annotations

import json

from sceneman_cli.concepts.steps import Step

SCHEMA_ID = "https://sceneman.invalid/schemas/steps.schema.json"


def step_json_schema() -> dict:
    schema = Step.model_json_schema()
    schema["description"] = "One line of a sceneman step file (JSONL): a robot's pose, objects and words."
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "$id": SCHEMA_ID, **schema}


def step_json_schema_text() -> str:
    return json.dumps(step_json_schema(), indent=2, sort_keys=True) + "\n"


if __name__ == "__main__":
    print(step_json_schema_text(), end="")
