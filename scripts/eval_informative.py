"""Baselines of ``AUVInformative-v0`` on fixed missions, on common noise (docs/MODEL.md §6).

    python scripts/eval_informative.py [--episodes 16] [--out eval_informative.json]
        [--force] [--quick]

For the default coastal mission at each budget tier and for two random-field missions at
the default budget: the straight-segment reference, the paper's decoupled method, the
budget-aware planner (calibrated on seeds 10000..) and the greedy law; per agent the mean
delivered information (SE), the reach rate, and the mean certified bound. ``--quick``: the
default mission at the default budget only.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.envs.informative_config import BUDGET_TIERS, InformativeConfig
from auv_gym.io import write_json_atomic
from baselines.informative.agents import GreedyAgent
from baselines.informative.evaluate import (
    calibrated_plan,
    plan_tracker,
    rollout,
    straight_reference,
    suite_missions,
)
from baselines.informative.paths import LegModel
from baselines.informative.planner import adaptive_plan, paper_plan


def summary(rec: dict[str, Any]) -> dict[str, float]:
    d = rec["delivered"]
    return {
        "delivered_mean": float(d.mean()),
        "delivered_se": float(d.std(ddof=1) / np.sqrt(len(d))) if len(d) > 1 else 0.0,
        "reach_rate": float(rec["reached"].mean()),
        "bound_mean": float(rec["bound"].mean()),
        "fraction_of_bound": float(np.mean(d / rec["bound"])),
        "time_mean": float(rec["time"].mean()),
        "reasons": {
            str(k): int(v)
            for k, v in zip(*np.unique(rec["reason"].astype(str), return_counts=True), strict=True)
        },
    }


def evaluate_case(
    mission: Any, cfg: InformativeConfig, model: LegModel, seeds: list[int]
) -> dict[str, Any]:
    n = len(seeds)
    t0 = time.perf_counter()
    pp = paper_plan(mission.field, mission.start, mission.end)
    ap = adaptive_plan(mission.field, mission.start, mission.end)
    plan, log = calibrated_plan(mission, cfg, model)
    agents = {
        "paper": plan_tracker(model, pp, n, cfg),
        "adaptive": plan_tracker(model, ap, n, cfg),
        "budget_aware": plan_tracker(model, plan, n, cfg),
        "greedy": GreedyAgent(model),
    }
    out: dict[str, Any] = {"straight_reference": straight_reference(mission, cfg)}
    for name, agent in agents.items():
        out[name] = summary(rollout(mission, cfg, agent, seeds))
    out["paper_plan"] = pp.tolist()
    out["adaptive_plan"] = ap.tolist()
    out["budget_plan"] = plan.tolist()
    out["calibration"] = log
    out["seconds"] = time.perf_counter() - t0
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=16)
    ap.add_argument("--out", type=Path, default=Path("eval_informative.json"))
    ap.add_argument("--force", action="store_true")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    if args.episodes < 2:
        print("eval_informative: --episodes must be >= 2", file=sys.stderr)
        return 2
    if args.out.exists() and not args.force:
        print(f"eval_informative: {args.out} exists (pass --force to replace it)", file=sys.stderr)
        return 2
    base = InformativeConfig()
    model = LegModel.for_physics(base.physics)
    missions = suite_missions(base)
    seeds = list(range(args.episodes))
    cases = [(env_id, budget, missions[0]) for env_id, budget in BUDGET_TIERS]
    cases += [("AUVInformative-v0", base.time_budget, m) for m in missions[1:]]
    if args.quick:
        cases = [("AUVInformative-v0", base.time_budget, missions[0])]
    results = []
    for env_id, budget, mission in cases:
        res = evaluate_case(mission, base.replace(time_budget=budget), model, seeds)
        res.update(env_id=env_id, time_budget=budget, mission=mission.name)
        results.append(res)
        keys = ("paper", "adaptive", "budget_aware", "greedy")
        line = "  ".join(
            f"{k} {res[k]['delivered_mean']:.3f} ({res[k]['reach_rate']:.2f})" for k in keys
        )
        print(f"{env_id} {mission.name}: straight {res['straight_reference']:.3f}  {line}  "
              f"bound {res['paper']['bound_mean']:.2f}", flush=True)  # fmt: skip
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_json_atomic(args.out, {"episodes": args.episodes, "results": results})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
