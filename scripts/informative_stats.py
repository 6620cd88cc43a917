"""The informative suite's baselines with rliable-style statistics (issue 19 targets).

    python scripts/informative_stats.py [--reach FILE ...] [--reps 2000]
        [--out results/informative] [--force]
    python scripts/informative_stats.py reach --tier informative --mission default
        --episodes 64 --out results/informative/reach_default.json

From the shipped references of ``informative-v2`` (32 episodes per mission, common noise):
per tier and agent the mean over missions and the pooled IQM of the delivered
information, the paired ratio to the paper's decoupled method, the score (0 = paper,
1 = the tier's strongest baseline), the fraction of the certified bound and the reach
rate, each with a 95 % stratified-bootstrap interval (strata = missions; the reach rate
with its exact Clopper-Pearson interval). Writes ``suite_stats.json`` and
``suite_stats.csv``; ``--reach FILES`` pools reach runs into the budget-aware planner's
reach rate per tier. A reach run (``reach --tier T --mission M --episodes N --out F``)
flies the budget-aware plan (the shipped one, HJB-tracked) on N further episodes (seeds
1000 ..., disjoint from the suite's).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.benchmark.bootstrap import pooled_iqm, stratified_bootstrap, stratified_mean
from auv_gym.benchmark.informative_scoring import paired_score
from auv_gym.benchmark.informative_suite import (
    INFORMATIVE_TIERS,
    INFORMATIVE_VERSION,
    REFERENCE_AGENTS,
    load_informative_references,
    load_informative_suite,
    run_mission,
)
from auv_gym.io import write_json_atomic, write_text_atomic

#: First seed of the reach runs (the suite's are 0 .. 31).
REACH_SEED = 1000


def clopper_pearson(k: int, n: int) -> tuple[float, float]:
    from scipy.stats import binomtest

    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="exact")
    return float(ci.low), float(ci.high)


def agent_row(tier: str, agent: str, refs: Any, names: list[str], reps: int) -> dict[str, Any]:
    d = [refs.delivered[agent][n] for n in names]
    p = [refs.delivered["paper"][n] for n in names]
    s = [refs.delivered[refs.strongest][n] for n in names]
    b = [refs.bound[n] for n in names]
    mean = stratified_bootstrap(d, stratified_mean, seed=1, reps=reps)
    q = stratified_bootstrap(d, pooled_iqm, seed=2, reps=reps)
    frac = stratified_bootstrap([x / y for x, y in zip(d, b, strict=True)], stratified_mean,
                                seed=3, reps=reps)  # fmt: skip
    paired = [np.stack([x, y], axis=1) for x, y in zip(d, p, strict=True)]

    def ratio(g: Any) -> float:
        num, den = stratified_mean([x[:, 0] for x in g]), stratified_mean([x[:, 1] for x in g])
        return num / den if den > 0 else float("inf")

    # at the short budget the paper's plan never reaches the end: no ratio to it
    rat = stratified_bootstrap(paired, ratio, seed=4, reps=reps) if stratified_mean(p) > 0 else None
    score, sci = paired_score(d, p, s)
    reached = np.concatenate([refs.reached[agent][n] for n in names])
    lo, hi = clopper_pearson(int(reached.sum()), reached.size)
    return {
        "tier": tier, "agent": agent, "episodes": int(reached.size),
        "mean": mean.value, "mean_lo": mean.low, "mean_hi": mean.high,
        "iqm": q.value, "iqm_lo": q.low, "iqm_hi": q.high,
        "ratio_to_paper": rat and rat.value, "ratio_lo": rat and rat.low,
        "ratio_hi": rat and rat.high,
        "score": score, "score_lo": sci[0], "score_hi": sci[1],
        "fraction_of_bound": frac.value, "fraction_lo": frac.low, "fraction_hi": frac.high,
        "reach": float(reached.mean()), "reach_lo": lo, "reach_hi": hi,
    }  # fmt: skip


def reach_run(
    tier: str,
    mission: str,
    episodes: int,
    budget_plans: Path | None,
    seed_from: int = REACH_SEED,
    calibrate: bool = False,
) -> dict[str, Any]:
    """The budget-aware plan (the shipped one, or from ``budget_plans``, an
    ``eval_informative.py`` results file, or with ``calibrate`` the rebuild's
    ``calibrated_plan`` of this code), HJB-tracked, on ``episodes`` fresh seeds."""
    from baselines.informative.evaluate import calibrated_plan, plan_tracker
    from baselines.informative.paths import LegModel
    from baselines.informative.suite import _budget_plans

    tiers, _ = load_informative_suite()
    t = tiers[tier]
    m = next(x for x in t.missions if x.name == mission)
    model = LegModel.for_physics(t.config.physics)
    if calibrate:
        plan = calibrated_plan(m, t.config, model)[0]
    elif budget_plans is not None:
        plan = _budget_plans(budget_plans, tier)[mission]
    else:
        plan = load_informative_references(tier).content["plans"][mission]["budget_aware"]
    seeds = list(range(seed_from, seed_from + episodes))
    agent = plan_tracker(model, np.asarray(plan), episodes, t.config)
    rec = run_mission(agent.act, t.config, m, seeds)
    r = rec["reached"]
    lo, hi = clopper_pearson(int(r.sum()), r.size)
    reasons = np.unique(rec["reason"].astype(str), return_counts=True)
    return {"tier": tier, "mission": mission, "episodes": episodes, "seeds_from": seed_from,
            "plan": np.asarray(plan).tolist(), "reached": r.tolist(),
            "delivered": rec["delivered"].tolist(), "reach": float(r.mean()),
            "reach_lo": lo, "reach_hi": hi, "delivered_mean": float(rec["delivered"].mean()),
            "reasons": {str(k): int(v) for k, v in zip(*reasons, strict=True)}}  # fmt: skip


def pooled_reach(rows: list[dict[str, Any]], runs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per tier with reach runs: the budget-aware planner's reach over the suite's episodes
    and the reach runs' together (Clopper-Pearson)."""
    out = []
    for tier in sorted({r["tier"] for r in runs}):
        suite = next(r for r in rows if r["tier"] == tier and r["agent"] == "budget_aware")
        mine = [r for r in runs if r["tier"] == tier]
        k = round(suite["reach"] * suite["episodes"]) + sum(sum(r["reached"]) for r in mine)
        n = suite["episodes"] + sum(r["episodes"] for r in mine)
        lo, hi = clopper_pearson(int(k), int(n))
        out.append({"tier": tier, "reached": int(k), "episodes": int(n), "reach": k / n,
                    "reach_lo": lo, "reach_hi": hi,
                    "runs": [{a: v for a, v in r.items() if a not in ("reached", "delivered")}
                             for r in mine]})  # fmt: skip
    return out


def reach_main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description="the budget-aware planner's reach rate")
    ap.add_argument("--tier", default="informative")
    ap.add_argument("--mission", default="default")
    ap.add_argument("--episodes", type=int, default=64)
    ap.add_argument("--budget-plans", type=Path, default=None)
    ap.add_argument("--calibrate", action="store_true",
                    help="calibrate the plan as the rebuild does instead of the shipped one")  # fmt: skip
    ap.add_argument("--seed-from", type=int, default=REACH_SEED)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--force", action="store_true")
    args = ap.parse_args(argv)
    if args.episodes < 1 or args.seed_from < REACH_SEED:
        print(f"informative_stats reach: --episodes must be >= 1, --seed-from >= {REACH_SEED} "
              "(the suite's seeds are below)", file=sys.stderr)  # fmt: skip
        return 2
    if args.out.exists() and not args.force:
        print(f"informative_stats reach: {args.out} exists (pass --force)", file=sys.stderr)
        return 2
    res = reach_run(args.tier, args.mission, args.episodes, args.budget_plans, args.seed_from,
                    args.calibrate)  # fmt: skip
    write_json_atomic(args.out, res)
    print(f"reach {args.tier} {args.mission}: {res['reach']:.4f} [{res['reach_lo']:.4f}, "
          f"{res['reach_hi']:.4f}] {res['reasons']}")  # fmt: skip
    return 0


def _ci(r: dict[str, Any], key: str, lo: str, hi: str, fmt: str = ".2f") -> str:
    if r[key] is None:
        return "--"
    return f"{r[key]:{fmt}} [{r[lo]:{fmt}}, {r[hi]:{fmt}}]"


def markdown(rows: list[dict[str, Any]], reach: list[dict[str, Any]]) -> str:
    """The README's table of ``rows`` and the pooled reach rates."""
    head = ("| tier | agent | mean information | IQM | x paper | score | fraction of bound "
            "| reached |\n|---|---|---|---|---|---|---|---|\n")  # fmt: skip
    body = "".join(
        f"| {r['tier']} | {r['agent']} | {_ci(r, 'mean', 'mean_lo', 'mean_hi')} | "
        f"{_ci(r, 'iqm', 'iqm_lo', 'iqm_hi')} | {_ci(r, 'ratio_to_paper', 'ratio_lo', 'ratio_hi')} | "
        f"{_ci(r, 'score', 'score_lo', 'score_hi')} | "
        f"{_ci(r, 'fraction_of_bound', 'fraction_lo', 'fraction_hi', '.3f')} | "
        f"{round(r['reach'] * r['episodes'])}/{r['episodes']} |\n"
        for r in rows
    )
    tail = "".join(
        f"\nBudget-aware planner, tier {p['tier']}: reached {p['reached']}/{p['episodes']} = "
        f"{100 * p['reach']:.2f} % (95 % Clopper-Pearson [{100 * p['reach_lo']:.2f}, "
        f"{100 * p['reach_hi']:.2f}] %), the suite's episodes and the reach runs pooled.\n"
        for p in reach
    )
    return head + body + tail


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["reach"]:
        return reach_main(argv[1:])
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--reach",
        type=Path,
        nargs="*",
        default=[],
        help="reach-run files (from the 'reach' command) to pool per tier",
    )
    ap.add_argument("--reps", type=int, default=2000)
    ap.add_argument("--out", type=Path, default=Path("results/informative"))
    ap.add_argument("--force", action="store_true")
    args = ap.parse_args(argv)
    if args.reps < 1:
        print("informative_stats: --reps must be >= 1", file=sys.stderr)
        return 2
    out_json, out_csv = args.out / "suite_stats.json", args.out / "suite_stats.csv"
    if (out_json.exists() or out_csv.exists()) and not args.force:
        print(f"informative_stats: {out_json} exists (pass --force)", file=sys.stderr)
        return 2
    tiers, _ = load_informative_suite()
    rows = []
    for tier in INFORMATIVE_TIERS:
        refs = load_informative_references(tier)
        names = [m.name for m in tiers[tier].missions]
        rows += [agent_row(tier, a, refs, names, args.reps) for a in REFERENCE_AGENTS]
        for r in rows[-len(REFERENCE_AGENTS) :]:
            print(f"{tier:18s} {r['agent']:13s} mean {r['mean']:.3f} [{r['mean_lo']:.3f}, "
                  f"{r['mean_hi']:.3f}]  IQM {r['iqm']:.3f}  x paper {r['ratio_to_paper']}  "
                  f"reach {r['reach']:.3f}", flush=True)  # fmt: skip
    reach = pooled_reach(rows, [json.loads(p.read_text(encoding="utf-8")) for p in args.reach])
    args.out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(out_json, {"suite_version": INFORMATIVE_VERSION, "reps": args.reps,
                                 "rows": rows, "reach_runs": reach})  # fmt: skip
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
    write_text_atomic(out_csv, buf.getvalue())
    table = markdown(rows, reach)
    write_text_atomic(args.out / "suite_stats.md", table)
    print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
