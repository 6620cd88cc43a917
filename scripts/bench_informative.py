"""Throughput of the native ``AUVInformative-v0`` vector env beside ``AUVWaypoint-v0``'s,
measured in the same run (interleaved repeats; the ratio is the portable figure).

    python scripts/bench_informative.py [--num-envs 1024] [--steps 600] [--repeats 3]
        [--clock wall|cpu]

Both envs: GP currents on (the informative default), random actions, NEXT_STEP autoreset.
Pin to one core with ``taskset -c 0`` for the "one core" figure.
"""

from __future__ import annotations

import argparse
import sys
import time

import gymnasium as gym
import numpy as np

import auv_gym  # noqa: F401

#: The clock of :func:`rate`: wall time, or the process's CPU time (``--clock cpu``), which on
#: a loaded machine leaves out the time the process waited for a core.
CLOCK = {"wall": time.perf_counter, "cpu": time.process_time}


def rate(env_id: str, num_envs: int, steps: int, clock: str = "wall", **kwargs: object) -> float:
    """Env-steps per second over ``steps`` vector steps after a warm-up of 300."""
    env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (16, num_envs, 1)).astype(np.float32)
    for i in range(300):  # warm-up: the first noise chunks, caches
        env.step(acts[i % 16])
    now = CLOCK[clock]
    t0 = now()
    for i in range(steps):
        env.step(acts[i % 16])
    out = num_envs * steps / (now() - t0)
    env.close()
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--num-envs", type=int, default=1024)
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--clock", choices=tuple(CLOCK), default="wall")
    args = ap.parse_args(argv)
    if args.num_envs < 1 or args.steps < 1 or args.repeats < 1:
        print("bench_informative: --num-envs, --steps and --repeats must be >= 1", file=sys.stderr)
        return 2
    way, inf, inf_copy = [], [], []
    for _ in range(args.repeats):
        c = args.clock
        way.append(rate("AUVWaypoint-v0", args.num_envs, args.steps, c, current_model="gradient"))
        inf.append(rate("AUVInformative-v0", args.num_envs, args.steps, c, copy=False))
        inf_copy.append(rate("AUVInformative-v0", args.num_envs, args.steps, c, copy=True))
    w, i = max(way), max(inf)
    print(f"AUVWaypoint-v0    {w / 1e6:.3f} M env-steps/s (best of {args.repeats})")
    print(f"AUVInformative-v0 {i / 1e6:.3f} M env-steps/s (best of {args.repeats}, copy=False)")
    c = max(inf_copy)
    print(f"AUVInformative-v0 {c / 1e6:.3f} M env-steps/s (copy=True, a fresh array per step)")
    print(f"ratio informative / waypoint = {i / w:.3f} at {args.num_envs} sub-envs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
