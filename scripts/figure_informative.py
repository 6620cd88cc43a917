"""A Fig. 6-like figure for ``AUVInformative-v0``: the paths of the paper's decoupled
method, the budget-aware planner, the greedy law and the shipped learned policy over ``R``
on the default mission, episode seed 0 for all (the same noise), measurement sites as
dots, the paper's waypoints.

    python scripts/figure_informative.py [--results EVAL_INFORMATIVE_RESULTS.json]
        [--learned informative/ppo_informative | --learned none]
        [--out results/informative/fig_informative.png] [--force]

The plans are the shipped suite references' (tier ``informative``, mission ``default``),
or with ``--results`` those of a ``scripts/eval_informative.py`` results file (default
mission, default budget), so nothing is re-planned.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.envs.informative_config import InformativeConfig
from auv_gym.io import write_atomic
from baselines.informative.agents import GreedyAgent
from baselines.informative.evaluate import plan_tracker, rollout, suite_missions
from baselines.informative.learned import PolicyAgent
from baselines.informative.paths import LegModel
from baselines.shipped import load_shipped


def _default_case(results: Path | None) -> dict[str, Any]:
    """The default mission's budget and plans: from ``results`` (an
    ``eval_informative.py`` file) or the shipped references of tier ``informative``."""
    if results is None:
        from auv_gym.benchmark.informative_suite import load_informative_references

        refs = load_informative_references("informative").content
        plans = refs["plans"]["default"]
        return {"time_budget": refs["time_budget"], "paper_plan": plans["paper"],
                "budget_plan": plans["budget_aware"]}  # fmt: skip
    data = json.loads(results.read_text())
    return next(
        r
        for r in data["results"]
        if r["env_id"] == "AUVInformative-v0" and r["mission"] == "default"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", type=Path, default=None)
    ap.add_argument("--out", type=Path, default=Path("results/informative/fig_informative.png"))
    ap.add_argument("--force", action="store_true")
    ap.add_argument(
        "--learned", default="informative/ppo_informative",
        help="shipped model whose path is drawn too (baselines.load_shipped name), or 'none'",
    )  # fmt: skip
    args = ap.parse_args(argv)
    if args.out.exists() and not args.force:
        print(
            f"figure_informative: {args.out} exists (pass --force to replace it)", file=sys.stderr
        )
        return 2
    try:
        case = _default_case(args.results)
    except (OSError, ValueError, KeyError, StopIteration) as exc:
        where = args.results or "the shipped references"
        print(f"figure_informative: cannot read the default case from {where}: {exc}",
              file=sys.stderr)  # fmt: skip
        return 2
    learned = None
    if args.learned != "none":
        try:
            learned = load_shipped(args.learned)
        except (OSError, ValueError, KeyError) as exc:
            print(f"figure_informative: --learned {args.learned}: {exc}", file=sys.stderr)
            return 2
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cfg = InformativeConfig(time_budget=case["time_budget"])
    model = LegModel.for_physics(cfg.physics)
    m = suite_missions(cfg, n_random=0)[0]
    pp, bp = np.array(case["paper_plan"]), np.array(case["budget_plan"])
    agents = {
        "paper (decoupled)": (plan_tracker(model, pp, 1, cfg), "k"),
        "budget-aware": (plan_tracker(model, bp, 1, cfg), "tab:red"),
        "greedy": (GreedyAgent(model), "tab:blue"),
    }
    if learned is not None:
        agents[f"learned ({args.learned})"] = (PolicyAgent(learned), "tab:orange")
    f = m.field
    fig, ax = plt.subplots(figsize=(7.5, 8))
    ax.contourf(
        f.lon, f.lat, np.where(f.land, np.nan, f.values), levels=20, cmap="Greys", alpha=0.6
    )
    ax.contourf(f.lon, f.lat, f.land.astype(float), levels=[0.5, 1.5], colors=["tab:green"])
    for label, (agent, color) in agents.items():
        rec = rollout(m, cfg, agent, [0])
        ax.plot(*rec["path"].T, color=color, lw=1.0,
                label=f"{label}: {rec['delivered'][0]:.2f} ({rec['reason'][0]})")  # fmt: skip
        ax.plot(*rec["sites"].T, "o", color=color, ms=5, mec="k", mew=0.5)
    ax.plot(*pp.T, "x", color="k", ms=6, label="paper's waypoints")
    ax.set_xlim(-125.0, -121.6)
    ax.set_ylim(36.1, 38.3)
    ax.set_aspect("equal")
    ax.set_xlabel("lon")
    ax.set_ylabel("lat")
    ax.set_title(f"AUVInformative-v0, budget {cfg.time_budget:g}, seed 0 (same noise)")
    ax.legend(loc="lower left", fontsize=8)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(args.out, lambda fh: fig.savefig(fh, format="png", dpi=110, bbox_inches="tight"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
