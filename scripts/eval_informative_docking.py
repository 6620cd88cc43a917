"""Score learned ``AUVInformative-v0`` models with the pursuit docking law (issue 19).

    python scripts/eval_informative_docking.py MODEL.zip [MODEL.zip ...] --out DIR
        [--radius 0.5] [--gain 3] [--episodes 0] [--force]

Each model, wrapped in :class:`baselines.informative.docking.DockingPolicy`, is scored by
``auv_gym.benchmark.evaluate(policy, tier="informative")`` on the package suite (paired
with the shipped references). Writes ``DIR/docking.json``: every model's result, and over
the models rliable's IQM and mean of the benchmark scores with 95 % stratified-bootstrap
intervals; and of the per-mission scores (models x missions, the missions as strata), with
P(X > paper).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("models", type=Path, nargs="+")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--radius", type=float, default=0.5)
    ap.add_argument("--gain", type=float, default=3.0)
    ap.add_argument("--episodes", type=int, default=0, help="per mission; 0 = all")
    ap.add_argument("--force", action="store_true", help="replace an existing docking.json")
    args = ap.parse_args(argv)
    name = "eval_informative_docking"
    missing = [str(p) for p in args.models if not p.is_file()]
    if missing:
        print(f"{name}: no model file {missing[0]}", file=sys.stderr)
        return 2
    target = args.out / "docking.json"
    if target.exists() and not args.force:
        print(f"{name}: {target} exists (pass --force)", file=sys.stderr)
        return 2
    from stable_baselines3 import PPO

    from auv_gym.benchmark import evaluate
    from auv_gym.io import write_json_atomic
    from baselines.informative.docking import DockingPolicy
    from baselines.informative.learned import seed_statistics

    try:
        DockingPolicy(PPO.load(str(args.models[0]), device="cpu"), args.radius, args.gain)
    except ValueError as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    runs = []
    for path in args.models:
        pol = DockingPolicy(PPO.load(str(path), device="cpu"), args.radius, args.gain)
        res = evaluate(pol, tier="informative", episodes=args.episodes or None)
        print(f"{path}: {res.summary_line()}", flush=True)
        runs.append({"model": str(path), **res.to_dict()})
    scores = np.array([[r["score"]] for r in runs])
    st = seed_statistics(scores, np.zeros((1, 1))) if len(runs) > 1 else None
    per = np.array([[m["score"] for m in r["missions"]] for r in runs])
    pm = seed_statistics(per, np.zeros((1, per.shape[1]))) if len(runs) > 1 else None
    out = {"radius": args.radius, "gain": args.gain, "runs": runs,
           "over_models": None if st is None else {k: st[k] for k in ("iqm", "mean")},
           "per_mission_over_models": None if pm is None else {
               k: pm[k] for k in ("iqm", "mean", "p_better_than_reference")},
           "seconds": round(time.perf_counter() - t0, 1)}  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(target, out)
    if st is not None:
        print("IQM", st["iqm"], "mean", st["mean"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
