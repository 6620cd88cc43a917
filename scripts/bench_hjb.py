"""Benchmark: the paper's Jacobi value iteration against the fast solvers, same config, same run.

Reports wall times, the time ratio, iteration counts and the max difference of the value
tables on the default grid (120 x 128, 41 controls, tol 1e-10), then the time to solve
the 4x finer grid (480 x 512) to its fixed point (final Bellman residual).

    python scripts/bench_hjb.py --out reports/bench_hjb.json

Targets: fast method >= 30x faster than Jacobi at tol 1e-10 on the default grid; the 4x
finer grid in < 30 s. ``OPENBLAS_NUM_THREADS`` defaults to 1 here: the solvers are
single-threaded and threaded BLAS on a shared machine only adds contention.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402

import numpy as np  # noqa: E402

from auv_gym.hjb import HJBConfig, HJBSolution, solve_hjb  # noqa: E402
from auv_gym.hjb.relative.solvers import bellman_residual  # noqa: E402
from auv_gym.io import write_json_atomic  # noqa: E402


def _fast_and_jacobi(config: HJBConfig, repeats: int) -> tuple[dict[str, object], HJBSolution]:
    """Policy iteration (median of ``repeats``) against Jacobi value iteration."""
    fast_runs = [solve_hjb(config, method="policy_iteration") for _ in range(repeats)]
    fast = fast_runs[0]
    t_fast = statistics.median(s.wall_time for s in fast_runs)
    print(f"policy_iteration: {t_fast:.3f} s (median of {repeats}), "
          f"{fast.iterations} policies, residual {fast.residual:.2e}", flush=True)  # fmt: skip
    jacobi = solve_hjb(config, method="value_iteration", progress=True)
    diff_j = float(np.max(np.abs(jacobi.value - fast.value)))
    print(f"value_iteration (Jacobi): {jacobi.wall_time:.2f} s, {jacobi.iterations} sweeps, "
          f"error bound {jacobi.error_bound:.2e}; max |V_J - V_PI| = {diff_j:.2e}; "
          f"ratio {jacobi.wall_time / t_fast:.1f}x", flush=True)  # fmt: skip
    result: dict[str, object] = {
        "policy_iteration": {
            "seconds_median": t_fast,
            "seconds_all": [s.wall_time for s in fast_runs],
            "iterations": fast.iterations,
            "residual": fast.residual,
        },
        "value_iteration_jacobi": {
            "seconds": jacobi.wall_time,
            "iterations": jacobi.iterations,
            "error_bound": jacobi.error_bound,
            "max_abs_diff_vs_policy_iteration": diff_j,
        },
        "speedup_jacobi_over_policy_iteration": jacobi.wall_time / t_fast,
    }
    return result, fast


def _gauss_seidel(config: HJBConfig, fast: HJBSolution) -> dict[str, object]:
    gs = solve_hjb(config, method="gauss_seidel", progress=True)
    diff_g = float(np.max(np.abs(gs.value - fast.value)))
    print(f"gauss_seidel (red-black): {gs.wall_time:.2f} s, {gs.iterations} sweeps; "
          f"max |V_GS - V_PI| = {diff_g:.2e}", flush=True)  # fmt: skip
    return {
        "seconds": gs.wall_time,
        "iterations": gs.iterations,
        "error_bound": gs.error_bound,
        "max_abs_diff_vs_policy_iteration": diff_g,
    }


def _fine_grid(config: HJBConfig, fast: HJBSolution) -> dict[str, object]:
    fine_cfg = config.replace(n_r=4 * config.n_r, n_phi=4 * config.n_phi)
    fine = solve_hjb(fine_cfg, method="policy_iteration", progress=True)
    res = bellman_residual(fine_cfg, fine.value)
    print(f"fine grid {fine_cfg.n_r}x{fine_cfg.n_phi}: {fine.wall_time:.2f} s, "
          f"{fine.iterations} policies, Bellman residual {res:.2e}", flush=True)  # fmt: skip
    r = np.array([0.5, 1.0, 2.0, 3.0])
    gap = float(np.max(np.abs(fine.value_at(r, 0.0) - fast.value_at(r, 0.0))))
    return {
        "n_r": fine_cfg.n_r,
        "n_phi": fine_cfg.n_phi,
        "seconds": fine.wall_time,
        "iterations": fine.iterations,
        "bellman_residual": res,
        "max_abs_diff_vs_default_grid_at_phi0": gap,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="timed runs of the fast method")
    parser.add_argument("--skip-fine", action="store_true", help="skip the 480x512 grid")
    parser.add_argument("--skip-gauss-seidel", action="store_true", help="skip Gauss–Seidel")
    parser.add_argument("--out", default=None, help="write the results as JSON here")
    args = parser.parse_args()

    config = HJBConfig()
    print(f"default grid {config.n_r}x{config.n_phi}, {config.n_controls} controls, "
          f"tol {config.tol:g}", flush=True)  # fmt: skip
    result: dict[str, object] = {
        "machine": platform.platform(),
        "cpu_count": os.cpu_count(),
        "openblas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
        "config": config.to_dict(),
    }
    timings, fast = _fast_and_jacobi(config, args.repeats)
    result.update(timings)
    if not args.skip_gauss_seidel:
        result["gauss_seidel"] = _gauss_seidel(config, fast)
    if not args.skip_fine:
        result["fine_grid"] = _fine_grid(config, fast)
    if args.out:
        write_json_atomic(args.out, result)
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
