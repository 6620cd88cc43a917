"""``python -m baselines.sweep``: the same as ``auv-gym sweep``."""

import sys

from baselines.sweep.cli import sweep_main

sys.exit(sweep_main())
