"""The documentation that is generated or quoted from the code stays in step with it."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_the_task_file_reference_is_generated_from_the_current_schema():
    script = ROOT / "scripts" / "task_file_reference.py"
    result = subprocess.run(
        [sys.executable, str(script), "--check"], capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_the_reference_names_every_goal_and_every_planner_setting():
    from hyperjump.problems import schema

    page = (ROOT / "docs" / "task-file.md").read_text()
    for kind in schema.GOAL_KINDS:
        assert f"| `{kind}` |" in page
    for key in schema.PlannerSpec.model_fields:
        assert f"| `{key}` |" in page
