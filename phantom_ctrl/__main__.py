"""``python -m phantom_ctrl``: the ``phantom-ctrl`` command (:mod:`phantom_ctrl.commands`)."""

import sys

from phantom_ctrl.commands import main

sys.exit(main())
