"""Scoring time of one suite tier, beside the raw vector env stepping as many steps.

    python scripts/bench_suite.py [--tiers currents] [--policies numpy,hjb,mlp] [--out FILE.json]

For each tier and policy: the wall time of ``auv_gym.benchmark.evaluate`` (both tracks,
every episode of the suite) and, in the same process, the peer: the native vector env of
the same batch sizes stepped for the same number of steps with a precomputed action
(no policy, no bookkeeping), so their ratio is the harness's and the policy's share. The
policies: ``numpy`` (the heading law ``clip(3 phi)`` as a lambda), ``hjb`` (the blind HJB
law's table, ``baselines.suite.blind_agent``) and ``mlp`` (the shipped ``ppo_paper.zip``, a
64x64 torch MLP through SB3's ``predict``; needs the ``learn`` extra).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.benchmark import TIERS, evaluate, load_suite
from auv_gym.benchmark.runs import track_config
from auv_gym.envs.vector import AUVWaypointVectorEnv
from auv_gym.io import write_json_atomic


def make_policy(name: str, tier: str) -> Any:
    if name == "numpy":
        return lambda obs: np.clip(3.0 * obs[:, 1], -1.0, 1.0)
    if name == "hjb":
        from baselines.suite import blind_agent

        return blind_agent(tier)
    if name == "mlp":
        import torch
        from stable_baselines3 import PPO

        torch.set_num_threads(1)
        return PPO.load(str(Path("baselines/models/ppo_paper.zip")), device="cpu")
    raise SystemExit(f"--policies: unknown policy {name!r}; allowed: numpy, hjb, mlp")


def peer_seconds(tier: str, track: str, num_envs: int, steps: int) -> float:
    """The vector env alone: ``steps`` steps of ``num_envs`` sub-environments."""
    cfg = track_config(load_suite(), tier, track)
    env = AUVWaypointVectorEnv(num_envs=num_envs, config=cfg)
    env.reset(seed=list(range(num_envs)))
    action = np.zeros((num_envs, 1), dtype=np.float32)
    t0 = time.perf_counter()
    for _ in range(steps):
        env.step(action)
    return time.perf_counter() - t0


def bench(tier: str, policy_name: str) -> dict[str, Any]:
    suite = load_suite()
    policy = make_policy(policy_name, tier)
    t0 = time.perf_counter()
    res = evaluate(policy, tier=tier)
    wall = time.perf_counter() - t0
    dt = track_config(suite, tier, "mission").dt
    peer = 0.0
    steps = {}
    for track in ("mission", "leg"):
        steps[track] = int(math.ceil(res.max_episode_time[track] / dt)) + 1
        items = suite.missions[tier] if track == "mission" else suite.legs[tier]
        k = suite.mission_episodes if track == "mission" else suite.leg_episodes
        peer += peer_seconds(tier, track, k * len(items), steps[track])
    return {"tier": tier, "policy": policy_name, "evaluate_s": round(wall, 2),
            "peer_s": round(peer, 2), "ratio": round(wall / peer, 2), "steps": steps,
            "score": res.score, "leg_score": res.leg_score}  # fmt: skip


def main() -> None:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--tiers", default="currents", help=f"comma-separated, of {TIERS}, or all")
    p.add_argument("--policies", default="numpy,hjb")
    p.add_argument("--out", type=Path, default=None)
    a = p.parse_args()
    tiers = list(TIERS) if a.tiers == "all" else [t.strip() for t in a.tiers.split(",")]
    rows = []
    for name in [x.strip() for x in a.policies.split(",") if x.strip()]:
        total = 0.0
        for tier in tiers:
            row = bench(tier, name)
            total += row["evaluate_s"]
            rows.append(row)
            print(f"{tier:9s} {name:6s} evaluate {row['evaluate_s']:6.1f} s, raw vector env "
                  f"{row['peer_s']:6.1f} s (x{row['ratio']:.2f}), steps {row['steps']}, "
                  f"score {row['score']:.3f}, leg {row['leg_score']:.3f}", flush=True)  # fmt: skip
        print(f"{name}: {len(tiers)} tier(s) in {total:.1f} s")
    if a.out is not None:
        write_json_atomic(a.out, rows)


if __name__ == "__main__":
    main()
