"""Where the bundled task files are (the installed package's copy)."""

from pathlib import Path

from hyperjump import problems

TASKS = Path(problems.__file__).parent
BATON = TASKS / "baton.yaml"
PLANAR = TASKS / "planar_sphere.yaml"
BALL = TASKS / "three_finger_ball.yaml"
#: Test tasks of our own (not bundled): other hands, objects, goals, obstacles.
TEST_TASKS = Path(__file__).parent / "tasks"


def variant(base: Path, directory: Path, change, name: str = "task.yaml") -> Path:
    """A copy of the task ``base`` (its YAML, anchors expanded) changed by ``change(data)``,
    written to ``directory / name``."""
    import yaml

    data = yaml.safe_load(base.read_text())
    change(data)
    path = directory / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path
