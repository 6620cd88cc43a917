"""Benchmark the world-frame leg solver against a plain value iteration, in one run.

    python scripts/bench_hjb_world.py                    # 2-unit leg, RMS current 0.4 v
    python scripts/bench_hjb_world.py --strength 0.8 --length 1

Both solvers use the same grid, chain and stopping tolerance on one core
(``NUMBA_NUM_THREADS=1``; the kernels are serial): :func:`auv_gym.hjb.world.solver.solve_leg`
(characteristic-ordered Gauss–Seidel, closed-form minimiser over continuous ``u``,
coarse to fine) and :func:`auv_gym.hjb.world.solver.reference_solve` (Gauss–Seidel value
iteration in natural order over 21 controls, from ``V = 0``). Prints the seconds, the
sweeps, the speed ratio and the largest value difference (continuous ``u`` vs 21
controls).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from auv_gym.config import AUVConfig  # noqa: E402
from auv_gym.currents import CurrentBank  # noqa: E402
from auv_gym.hjb import HJBConfig  # noqa: E402
from auv_gym.hjb.world.solver import reference_solve, solve_leg  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--length", type=float, default=2.0, help="leg length, map units (default 2)")
    p.add_argument(
        "--strength", type=float, default=0.4, help="RMS current / v (default 0.4; 0 = none)"
    )
    p.add_argument("--h", type=float, default=0.025)
    p.add_argument("--n-theta", type=int, default=64)
    p.add_argument("--tol", type=float, default=1e-6)
    p.add_argument("--seed", type=int, default=0, help="current placement and leg direction")
    p.add_argument("--no-reference", action="store_true", help="time the fast solver only")
    args = p.parse_args(argv)
    if not args.length > 0 or args.strength < 0:
        print("bench_hjb_world: --length must be > 0 and --strength >= 0", file=sys.stderr)
        return 2
    rng = np.random.default_rng(args.seed)
    config = HJBConfig()
    current = None
    if args.strength > 0:
        env = AUVConfig(current_model="gradient", current_strength=args.strength)
        bank = CurrentBank.from_config(env)
        assert bank is not None
        placement = bank.draw_placement(rng)

        def current(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return bank.placement_velocity(placement, x, y)

        print(f"current: gradient GP at RMS {args.strength} v, placement {tuple(placement)}")
    angle = rng.uniform(-math.pi, math.pi)
    start = np.zeros(2)
    target = args.length * np.array([math.cos(angle), math.sin(angle)])
    res = {"h": args.h, "n_theta": args.n_theta, "tol": args.tol}
    solve_leg(config, (0.0, 0.0), (0.3, 0.0), margin=0.3, h=0.05, n_theta=16)  # compile
    reference_solve(config, (0.0, 0.0), (0.3, 0.0), margin=0.3, h=0.05, n_theta=16, tol=1e-3)
    t0 = time.perf_counter()
    fast = solve_leg(config, start, target, current, **res)
    t_fast = time.perf_counter() - t0
    print(
        f"leg {args.length} units, grid {fast.shape} (n_theta, nx, ny) = {np.prod(fast.shape):,} nodes, "
        f"tol {args.tol:g}"
    )
    print(
        f"solve_leg:       {t_fast:7.2f} s, {fast.sweeps} sweeps on the finest grid "
        f"({fast.total_sweeps} over {fast.levels} grids), residual {fast.residual:.1e}, "
        f"error bound {fast.error_bound:.1e}, V(start, heading to target) "
        f"{float(fast.value_at(0.0, 0.0, angle)):.4f}"
    )
    if args.no_reference:
        return 0
    value, sweeps, t_ref = reference_solve(config, start, target, current, **res)
    diff = value - fast.value
    print(f"reference (21 u): {t_ref:7.2f} s, {sweeps} sweeps")
    print(f"speed ratio:     {t_ref / t_fast:7.1f}x")
    print(
        f"V_ref - V_fast:  max {diff.max():.2e}, min {diff.min():.2e} (continuous u is never worse)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
