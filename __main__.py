"""``python -m hyperjump``: the ``hyperjump`` command."""

import sys

from hyperjump.cli import main

sys.exit(main())
