"""``python -m polyrl``: the ``polyrl`` command, for when its script is not on PATH."""

import sys

from polyrl.cli.main import main

sys.exit(main())
