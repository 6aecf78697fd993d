"""``python -m hyperjump``: the ``hyperjump`` command (``cli.main`` ends the process)."""

from hyperjump.cli import main

main()
