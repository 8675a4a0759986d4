"""``python -m identification``: the entry point of :mod:`phantom_ctrl.commands.identify`."""

import sys

from phantom_ctrl.commands.identify import main

__all__ = ["main"]

if __name__ == "__main__":
    sys.exit(main())
