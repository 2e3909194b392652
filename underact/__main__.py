"""``python -m underact <command> …``: the same as the ``underact`` console script (:mod:`underact.commands`)."""

import sys

from underact.commands import main

sys.exit(main())
