"""rliable aggregates (IQM, profiles, P(X > blind HJB)) of evaluation reports' scores.

    python scripts/aggregate.py reports/benchmark                 # = auv-gym aggregate
    python scripts/aggregate.py reports/multiseed --out reports/agg --reps 50000
    python scripts/aggregate.py --table scores.csv --out reports/agg

The work is in :func:`baselines.aggregate.aggregate` and
:func:`baselines.aggregate.write_aggregate`; ``--help`` lists the options.
"""

from __future__ import annotations

import sys

from baselines.aggregate import aggregate_main

if __name__ == "__main__":
    sys.exit(aggregate_main(sys.argv[1:]))
