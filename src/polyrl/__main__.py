"""``python -m polyrl``: the ``polyrl`` command, for when its script is not on PATH.

Under ``-m`` Python puts the current folder first on ``sys.path``; the ``polyrl`` script
does not. It is taken off, so that a ``.py`` file in the folder a command runs in (a
shared run directory, say, whose policy file names ``thatfile:Env-v0``) is not imported
as a module, and both commands see the same modules.
"""

import os
import sys

if sys.path and sys.path[0] in ("", os.getcwd()):
    del sys.path[0]

from polyrl.cli.main import main  # after the path is set

sys.exit(main())
