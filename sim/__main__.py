"""``python -m underact.sim MODEL``: see :mod:`underact.sim.run`."""

import sys

from underact.sim.run import main

sys.exit(main())
