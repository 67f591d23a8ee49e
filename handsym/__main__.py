"""``python -m handsym``: the same as the ``handsym`` command."""

import sys

from handsym.cli import main

sys.exit(main())
