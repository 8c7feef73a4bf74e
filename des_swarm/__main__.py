"""``python -m des_swarm``: the same as the ``des-swarm`` command."""

import sys

from .cli import main

sys.exit(main())
