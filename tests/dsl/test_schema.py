"""The JSON Schema is generated from the models and shipped in sync with them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from lfdc.dsl.taskfile import SCHEMA_PATH, task_schema, task_schema_text


def test_shipped_schema_matches_models() -> None:
    assert SCHEMA_PATH.read_text() == task_schema_text(), (
        "regenerate with: lfdc schema -o lfdc/dsl/schema/task-v1.schema.json"
    )


def test_schema_forbids_unknown_keys_and_tags_goals() -> None:
    schema = task_schema()
    assert schema["additionalProperties"] is False
    goal = schema["$defs"]["Segment"]["properties"]["goal"]
    assert goal["discriminator"]["propertyName"] == "type"


def test_cli_writes_schema(tmp_path: Path) -> None:
    out = tmp_path / "s.json"
    subprocess.run([sys.executable, "-m", "lfdc", "schema", "-o", str(out)], check=True)
    assert json.loads(out.read_text()) == task_schema()
