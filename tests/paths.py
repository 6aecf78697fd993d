"""Where the bundled task files are (the installed package's copy)."""

from pathlib import Path

from hyperjump import problems

TASKS = Path(problems.__file__).parent
BATON = TASKS / "baton.yaml"
PLANAR = TASKS / "planar_sphere.yaml"
