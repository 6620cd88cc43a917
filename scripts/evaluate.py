"""Benchmark PPO against HJB on the same missions, currents and noise (the main command).

    python scripts/evaluate.py                       # = auv-gym evaluate
    python scripts/evaluate.py --episodes 64 --random 4 --out reports/big

The same arguments as ``auv-gym evaluate --help``; the work is in
:func:`baselines.evaluation.evaluate` and :func:`baselines.evaluation.write_report`.
"""

from __future__ import annotations

import sys

from baselines.cli import main

if __name__ == "__main__":
    main(["evaluate", *sys.argv[1:]])
