"""Step-size study: does the HJB feedback, held over ``dt``, achieve the cost V it predicts?

Simulates ``u = control_at(r, phi)`` of the default-grid solution with the shared
Euler–Maruyama kinematics (no currents, one waypoint at distance ``r0``) for several
``dt``, and compares the mean cost (± standard error) with ``V(r0, phi0)`` of the default
grid and of a twice finer grid (closer to the continuous-time value).

    python scripts/bench_dt.py --episodes 2000 --markdown .notes/dt.md --csv reports/bench_dt.csv
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from auv_gym.hjb import HJBConfig, load_or_solve
from auv_gym.hjb.relative.simulate import simulate_feedback
from auv_gym.io import write_text_atomic


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=2000, help="episodes per (dt, phi0)")
    parser.add_argument("--r0", type=float, default=2.0, help="initial distance")
    parser.add_argument(
        "--phi0", type=float, nargs="+", default=[0.0, math.pi / 2, math.pi], help="angles"
    )
    parser.add_argument(
        "--dt", type=float, nargs="+", default=[0.05, 0.02, 0.01, 0.005, 0.0025], help="steps"
    )
    parser.add_argument("--seed", type=int, default=0, help="root seed")
    parser.add_argument("--markdown", default=None, help="write the Markdown table here")
    parser.add_argument("--csv", default=None, help="write the rows as CSV here")
    args = parser.parse_args()

    config = HJBConfig()
    solution = load_or_solve(config)
    fine = load_or_solve(config.replace(n_r=2 * config.n_r, n_phi=2 * config.n_phi))
    seeds = np.random.SeedSequence(args.seed).spawn(len(args.dt) * len(args.phi0))
    header = (
        "| dt | phi0 | mean cost ± SE | V (120x128) | gap vs V | V (240x256) | gap vs fine "
        "| reached |\n|---|---|---|---|---|---|---|---|\n"
    )
    rows = []
    csv = ["dt,phi0,mean_cost,se,v_default,v_fine,reached_fraction,seconds"]
    k = 0
    for dt in args.dt:
        for phi0 in args.phi0:
            t0 = time.perf_counter()
            res = simulate_feedback(
                solution,
                args.r0,
                phi0,
                n_episodes=args.episodes,
                dt=dt,
                rng=np.random.default_rng(seeds[k]),
            )
            k += 1
            v = float(solution.value_at(args.r0, phi0))
            vf = float(fine.value_at(args.r0, phi0))
            m, se = res.mean_cost, res.standard_error
            rows.append(
                f"| {dt:g} | {phi0:.4f} | {m:.3f} ± {se:.3f} | {v:.3f} | {100 * (m - v) / v:+.2f} % "
                f"| {vf:.3f} | {100 * (m - vf) / vf:+.2f} % | {res.reached.mean():.4f} |"
            )
            csv.append(
                f"{dt},{phi0},{m},{se},{v},{vf},{res.reached.mean()},{time.perf_counter() - t0:.2f}"
            )
            print(rows[-1], flush=True)
    table = header + "\n".join(rows) + "\n"
    note = (
        f"HJB feedback (default grid 120x128, bilinear control_at) simulated with "
        f"euler_maruyama_step, no currents, sigma={config.sigma}, r0={args.r0}, "
        f"{args.episodes} episodes per row, control held over dt; "
        f"`python scripts/bench_dt.py` (seed {args.seed}).\n\n"
    )
    print(table)
    if args.markdown:
        write_text_atomic(args.markdown, "# Step-size study\n\n" + note + table)
    if args.csv:
        write_text_atomic(args.csv, "\n".join(csv) + "\n")


if __name__ == "__main__":
    main()
