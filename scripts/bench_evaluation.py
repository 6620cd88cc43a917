"""Wall time of the full evaluation's library path, split into rollouts and report.

    python scripts/bench_evaluation.py [--missions 2] [--episodes 8] [--repeats 3]

``baselines.evaluation.evaluate`` of the heading law and the current-compensating law on
``--missions`` random missions in the tiers calm and currents, then ``summarize`` and
``write_report`` (no figures) into a temporary folder; prints the median of ``--repeats``
runs of each part, after one untimed run (so that no import is timed). Run it under two trees (``PYTHONPATH=<tree>``) to pair them.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

from baselines.evaluation import (
    FIG6_SETTINGS,
    Agent,
    evaluate,
    random_missions,
    summarize,
    write_report,
)


def main() -> None:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--missions", type=int, default=2)
    p.add_argument("--episodes", type=int, default=8)
    p.add_argument("--repeats", type=int, default=3)
    args = p.parse_args()
    agents = {"heading-law": Agent.heading_law(), "compensating": Agent.compensating()}
    missions = random_missions(args.missions, 0)
    t_eval, t_report = [], []
    for k in range(args.repeats + 1):
        t0 = time.perf_counter()
        ev = evaluate(agents, missions, FIG6_SETTINGS[:2], args.episodes, progress=False)
        t1 = time.perf_counter()
        summarize(ev)
        with tempfile.TemporaryDirectory() as tmp:
            write_report(ev, tmp, figures=False, echo=False)
        if k:  # the first run warms up (imports, caches)
            t_eval.append(t1 - t0)
            t_report.append(time.perf_counter() - t1)
    print(f"evaluate {statistics.median(t_eval):.2f} s, summarize + report "
          f"{statistics.median(t_report):.2f} s (median of {args.repeats})")  # fmt: skip


if __name__ == "__main__":
    main()
