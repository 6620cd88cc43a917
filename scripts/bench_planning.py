"""Benchmark of the waypoint planner: speed, and what the strong option gains.

    python scripts/bench_planning.py [--out-dir reports/planning] [--seeds 10]
        [--multi-fields 3] [--multi-seeds 8] [--full-reference] [--skip-study]

1. Speed: the paper's full schedule (Appendix A) on the default field, ``--timing-seeds``
   runs; and incremental (O(N) deltas + exact batched rejections) against full O(N^2)
   re-evaluation of R_tot on the *same chain* in the same run (identical waypoints are
   checked). By default the reference runs a reduced schedule over the same temperature
   range (cooling 0.9, 2000 attempts / 20 successes: ~1/10 of the levels) and its cost per
   attempt is extrapolated to the full schedule; ``--full-reference`` runs it on the full
   schedule (minutes).
2. Study: ``paper`` vs ``adaptive`` vs the ``greedy`` and ``random`` baselines over many
   seeds, on the default field and on ``--multi-fields`` random multi-peak fields
   (:func:`auv_gym.fields.random_peaks_field`). Targets: full paper schedule < 2 s on one
   core, >= 10x faster than full re-evaluation.

Writes ``timing.json``, ``study.csv`` (one row per run) and ``study.json`` (summary).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import os
import platform
import statistics
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.fields import UncertaintyField, random_peaks_field
from auv_gym.io import write_text_atomic
from auv_gym.planning import AnnealingSchedule, default_endpoints, plan_waypoints

MULTI_START_END = (np.array([0.5, 0.5]), np.array([7.5, 0.5]))


def _same_chain(
    field: UncertaintyField,
    s: np.ndarray,
    e: np.ndarray,
    sched: AnnealingSchedule,
    initial: np.ndarray | None,
    label: str,
) -> dict[str, Any]:
    """Incremental vs full re-evaluation on one chain (same seed, same random numbers)."""
    fast = plan_waypoints(field, s, e, schedule=sched, seed=0, initial=initial)
    ref = plan_waypoints(
        field, s, e, schedule=sched, seed=0, initial=initial, incremental=False, progress=True
    )
    out = {
        "label": label,
        "schedule": asdict(sched),
        "levels": sched.n_levels,
        "attempts": fast.info["attempts"],
        "batched_attempts": fast.info["batched_attempts"],
        "incremental_cpu_seconds": fast.info["cpu_seconds"],
        "full_reevaluation_cpu_seconds": ref.info["cpu_seconds"],
        "same_chain": bool(np.array_equal(fast.waypoints, ref.waypoints)),
        "speedup": ref.info["cpu_seconds"] / fast.info["cpu_seconds"],
        "full_reevaluation_cpu_seconds_per_attempt": ref.info["cpu_seconds"] / ref.info["attempts"],
    }
    print(
        f"[timing] {label}: {out['attempts']} attempts ({out['batched_attempts']} batched), "
        f"incremental {out['incremental_cpu_seconds']:.2f} s vs full re-evaluation "
        f"{out['full_reevaluation_cpu_seconds']:.2f} s CPU: {out['speedup']:.1f}x, "
        f"identical chain: {out['same_chain']}",
        flush=True,
    )
    return out


def _paper_schedule_runs(
    field: UncertaintyField, s: np.ndarray, e: np.ndarray, seeds: int
) -> list[dict[str, Any]]:
    """The paper's full schedule on ``seeds`` seeds: CPU and wall seconds, attempts."""
    runs = []
    for seed in range(seeds):
        m = plan_waypoints(field, s, e, seed=seed)
        runs.append(
            {
                "seed": seed,
                "wall_seconds": m.info["seconds"],
                "cpu_seconds": m.info["cpu_seconds"],
                "attempts": m.info["attempts"],
                "batched_attempts": m.info["batched_attempts"],
                "total_reduction": m.total_reduction,
            }
        )
        print(
            f"[timing] paper schedule seed {seed}: {m.info['cpu_seconds']:.2f} s CPU "
            f"({m.info['seconds']:.2f} s wall), {m.info['attempts']} attempts, "
            f"R_tot {m.total_reduction:.4f}",
            flush=True,
        )
    return runs


def _reference_comparisons(
    field: UncertaintyField, s: np.ndarray, e: np.ndarray, full: bool
) -> list[dict[str, Any]]:
    """Incremental vs full re-evaluation: the full schedule, or a hot-to-cold run at a
    tenth of the levels (mostly scalar steps) and the cold tail (mostly batched)."""
    if full:
        return [_same_chain(field, s, e, AnnealingSchedule.paper(), None, "full paper schedule")]
    greedy = plan_waypoints(field, s, e, method="greedy").waypoints
    return [
        _same_chain(
            field,
            s,
            e,
            AnnealingSchedule(cooling=0.9),
            None,
            "paper schedule at cooling 0.9 (hot to cold)",
        ),
        _same_chain(
            field,
            s,
            e,
            AnnealingSchedule(t0=1e-5, cooling=0.8),
            greedy,
            "cold tail 1e-5 -> 1e-8 at cooling 0.8, from the greedy path",
        ),
    ]


def timing(args: argparse.Namespace) -> dict[str, Any]:
    field = UncertaintyField.default()
    s, e = default_endpoints(field)
    runs = _paper_schedule_runs(field, s, e, args.timing_seeds)
    med = statistics.median(r["cpu_seconds"] for r in runs)
    med_attempts = statistics.median(r["attempts"] for r in runs)
    comparisons = _reference_comparisons(field, s, e, args.full_reference)
    per_attempt = max(c["full_reevaluation_cpu_seconds_per_attempt"] for c in comparisons)
    out = {
        "machine": {
            "python": platform.python_version(),
            "cpu_count": os.cpu_count(),
            "load_average_1min": os.getloadavg()[0],
        },
        "paper_schedule_runs": runs,
        "paper_schedule_median_cpu_seconds": med,
        "same_chain_comparisons": comparisons,
        "full_reevaluation_extrapolated_paper_schedule_cpu_seconds": per_attempt * med_attempts,
        "speedup_paper_schedule_extrapolated": per_attempt * med_attempts / med,
    }
    print(
        f"[timing] paper schedule median {med:.2f} s CPU; extrapolated full-schedule speedup "
        f"{out['speedup_paper_schedule_extrapolated']:.1f}x",
        flush=True,
    )
    return out


def study(args: argparse.Namespace) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    problems: list[tuple[str, UncertaintyField, np.ndarray, np.ndarray, int]] = []
    field = UncertaintyField.default()
    s, e = default_endpoints(field)
    problems.append(("default", field, s, e, args.seeds))
    for k in range(args.multi_fields):
        mf = random_peaks_field(np.random.default_rng(1000 + k))
        problems.append((f"peaks-{1000 + k}", mf, *MULTI_START_END, args.multi_seeds))
    rows: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    for name, f, s, e, n_seeds in problems:
        for method in ("greedy", "random", "paper", "adaptive"):
            seeds = [0] if method == "greedy" else range(n_seeds)
            for seed in seeds:
                m = plan_waypoints(f, s, e, seed=seed, method=method)
                rows.append(
                    {
                        "field": name,
                        "method": method,
                        "seed": seed,
                        "total_reduction": m.total_reduction,
                        "seconds": m.info["seconds"],
                        "cpu_seconds": m.info["cpu_seconds"],
                        "attempts": m.info.get("attempts", 0),
                    }
                )
                print(
                    f"[study {time.perf_counter() - t0:6.0f} s] {name} {method} seed {seed}: "
                    f"R_tot {m.total_reduction:.4f} ({m.info['seconds']:.1f} s)",
                    flush=True,
                )
    return rows, _summarize(rows, [p[0] for p in problems])


def _summarize(rows: list[dict[str, Any]], names: list[str]) -> dict[str, Any]:
    """Per field: the best value found, and per method its mean, range and CPU time."""
    summary: dict[str, Any] = {}
    for name in names:
        sel = [r for r in rows if r["field"] == name]
        best = max(r["total_reduction"] for r in sel)
        per: dict[str, Any] = {"best_found": best}
        for method in ("greedy", "random", "paper", "adaptive"):
            v = np.array([r["total_reduction"] for r in sel if r["method"] == method])
            t = np.array([r["cpu_seconds"] for r in sel if r["method"] == method])
            per[method] = {
                "n": int(v.size),
                "mean": float(v.mean()),
                "min": float(v.min()),
                "max": float(v.max()),
                "std": float(v.std(ddof=1)) if v.size > 1 else 0.0,
                "mean_fraction_of_best": float(v.mean() / best),
                "min_fraction_of_best": float(v.min() / best),
                "mean_cpu_seconds": float(t.mean()),
            }
        per["adaptive_over_paper_mean"] = per["adaptive"]["mean"] / per["paper"]["mean"]
        summary[name] = per
    return summary


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out-dir", type=Path, default=Path("reports/planning"))
    ap.add_argument("--timing-seeds", type=int, default=3, help="paper-schedule timing runs")
    ap.add_argument(
        "--full-reference",
        action="store_true",
        help="run the full re-evaluation reference on the full paper schedule",
    )
    ap.add_argument("--seeds", type=int, default=10, help="seeds per method, default field")
    ap.add_argument("--multi-fields", type=int, default=3, help="random multi-peak fields")
    ap.add_argument("--multi-seeds", type=int, default=8, help="seeds per method, multi-peak")
    ap.add_argument("--skip-study", action="store_true")
    ap.add_argument("--skip-timing", action="store_true")
    args = ap.parse_args()
    if not args.skip_timing:
        write_text_atomic(args.out_dir / "timing.json", json.dumps(timing(args), indent=2))
    if not args.skip_study:
        rows, summary = study(args)
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
        write_text_atomic(args.out_dir / "study.csv", buf.getvalue())
        write_text_atomic(args.out_dir / "study.json", json.dumps(summary, indent=2))
        for name, per in summary.items():
            print(
                f"{name}: best {per['best_found']:.3f}; "
                + "; ".join(
                    f"{m} mean {per[m]['mean']:.3f} [{per[m]['min']:.3f}, {per[m]['max']:.3f}] "
                    f"({per[m]['mean_cpu_seconds']:.1f} s CPU)"
                    for m in ("greedy", "random", "paper", "adaptive")
                )
            )
    print(f"results in {args.out_dir}")


if __name__ == "__main__":
    main()
