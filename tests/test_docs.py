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


def test_every_link_and_path_of_the_readme_and_docs_is_in_the_repository():
    """Relative links ([text](path)) and the repository paths in backticks that the README
    and docs/ name exist; nothing points outside the repository."""
    import re

    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    missing = []
    for page in pages:
        text = page.read_text()
        assert "../shared" not in text, page.name
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
            if re.match(r"[a-z]+://", target):
                continue
            if not (page.parent / target).exists():
                missing.append(f"{page.name}: {target}")
        for path in re.findall(
            r"`((?:models|planner|problems|tests|benchmarks|scripts|examples|docs)/[\w./-]+)`",
            text,
        ):
            if not (ROOT / path).exists() and not any(ch in path for ch in "*<>"):
                missing.append(f"{page.name}: {path}")
    assert missing == []
