"""Paper Fig. 3: the maximally-informative path on the uncertainty-reduction field.

    python scripts/figure_fig3.py [--out reports/fig3.png] [--method paper] [--seed 0]
                                  [--mission mission.json] [--save-mission PATH]

Contours of R(p) (default: the shipped synthetic field), land in green, the N = 15 planned
points joined in order, p_1 and p_N on the coast. Plans with ``plan_waypoints`` unless
``--mission`` gives a saved one.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402

from auv_gym.fields import UncertaintyField  # noqa: E402
from auv_gym.io import write_atomic  # noqa: E402
from auv_gym.planning import METHODS, Mission, default_endpoints, plan_waypoints  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("reports/fig3.png"), help="PNG to write")
    ap.add_argument("--field", type=Path, default=None, help=".npz field (default: shipped)")
    ap.add_argument("--method", choices=METHODS, default="paper", help="planner")
    ap.add_argument("--seed", type=int, default=0, help="planner seed")
    ap.add_argument("--mission", type=Path, default=None, help="plot this saved mission instead")
    ap.add_argument("--save-mission", type=Path, default=None, help="also save the mission JSON")
    args = ap.parse_args()

    field = (
        UncertaintyField.default() if args.field is None else UncertaintyField.from_npz(args.field)
    )
    if args.mission is not None:
        try:
            mission = Mission.from_json(args.mission)
        except (OSError, ValueError) as exc:  # a missing or damaged file: a usage error
            print(f"{ap.prog}: error: --mission: {exc}", file=sys.stderr)
            raise SystemExit(2) from None
    else:
        start, end = default_endpoints(field)
        mission = plan_waypoints(
            field, start, end, seed=args.seed, method=args.method, progress=True
        )
    if args.save_mission is not None:
        mission.to_json(args.save_mission)

    fig, ax = plt.subplots(figsize=(6.0, 6.6))
    x, y = np.meshgrid(field.lon, field.lat)
    sea = np.ma.masked_where(field.land, field.values)
    cs = ax.contour(x, y, sea, levels=12, cmap="viridis", linewidths=0.8)
    fig.colorbar(cs, ax=ax, shrink=0.8, label="uncertainty reduction R(p)")
    ax.contourf(x, y, field.land.astype(float), levels=[0.5, 1.5], cmap=ListedColormap(["#7fbf7f"]))
    wp = mission.waypoints
    ax.plot(wp[:, 0], wp[:, 1], "-", color="k", lw=1.0)
    ax.plot(wp[1:-1, 0], wp[1:-1, 1], "o", ms=5, mfc="white", mec="k")
    for i, label in ((0, "$p_1$"), (len(wp) - 1, f"$p_{{{len(wp)}}}$")):
        ax.plot(*wp[i], "s", ms=7, color="tab:red")
        ax.annotate(label, wp[i], xytext=(6, -4), textcoords="offset points")
    ax.set_xlabel("lon (°)")
    ax.set_ylabel("lat (°)")
    ax.set_aspect("equal")
    ax.set_title(
        f"{field.name}: {mission.method} planner, N = {len(wp)}, "
        f"$D_R$ = {mission.d_r:g}, $V_R$ = {mission.v_r:g}\n$R_{{tot}}$ = {mission.total_reduction:.3f}",
        fontsize=9,
    )
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(args.out, lambda fh: fig.savefig(fh, dpi=150, format="png"))
    print(
        f"wrote {args.out}: R_tot = {mission.total_reduction:.4f} ({mission.method}, seed {mission.seed})"
    )


if __name__ == "__main__":
    main()
