"""Draw the paper's Fig. 4 (optimal feedback u(r, phi)) and Fig. 5 (E[T]) as PNG.

    python scripts/figures_hjb.py reports/figures            # default config (sigma 0.05)
    python scripts/figures_hjb.py reports/figures --sigma 0.25

Writes ``fig4_control[_sigma...].png`` and ``fig5_hitting_time[_sigma...].png`` into the
folder (default ``reports/figures/``). The solution comes from the cache (solved once).
"""

from __future__ import annotations

import argparse
import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from auv_gym.hjb import HJBConfig, load_or_solve, solve_hjb  # noqa: E402
from auv_gym.io import write_atomic  # noqa: E402


def _save(fig: plt.Figure, path: Path) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=150, bbox_inches="tight")
    plt.close(fig)
    write_atomic(path, lambda fh: fh.write(buf.getvalue()))
    print(f"wrote {path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", nargs="?", default="reports/figures", help="output folder")
    parser.add_argument("--sigma", type=float, default=None, help="noise intensity")
    parser.add_argument("--no-cache", action="store_true", help="solve instead of loading")
    args = parser.parse_args()

    config = HJBConfig() if args.sigma is None else HJBConfig(sigma=args.sigma)
    solve = solve_hjb if args.no_cache else load_or_solve
    sol = solve(config, progress=True)
    suffix = "" if args.sigma is None else f"_sigma{args.sigma:g}"
    folder = Path(args.folder)
    # Close the periodic seam for drawing: append phi = pi (== -pi).
    phi = np.append(sol.phi, np.pi)
    control = np.concatenate([sol.control, sol.control[:, :1]], axis=1)
    hitting = sol.hitting_time()
    hitting = np.concatenate([hitting, hitting[:, :1]], axis=1)
    title = (
        f"v={config.v}, sigma={config.sigma}, eps={config.epsilon}, rho_min={config.rho_min}; "
        f"grid {config.n_r}x{config.n_phi}"
    )

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    mesh = ax.pcolormesh(phi, sol.r, control, cmap="RdBu_r", vmin=-1, vmax=1, shading="gouraud")
    ax.contour(phi, sol.r, control, levels=[0.0], colors="k", linewidths=0.8)
    fig.colorbar(mesh, ax=ax, label="u")
    ax.set_xlabel("viewing angle phi [rad]")
    ax.set_ylabel("distance r")
    ax.set_xticks([-np.pi, -np.pi / 2, 0, np.pi / 2, np.pi], ["-pi", "-pi/2", "0", "pi/2", "pi"])
    ax.set_title(f"Fig. 4: optimal feedback u(r, phi)\n{title}", fontsize=9)
    _save(fig, folder / f"fig4_control{suffix}.png")

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    rows = sol.r < config.r_max  # the last row is the absorbing outer boundary (T = 0)
    levels = np.linspace(0.0, float(np.max(hitting[rows])), 25)
    filled = ax.contourf(phi, sol.r[rows], hitting[rows], levels=levels, cmap="viridis")
    ax.contour(phi, sol.r[rows], hitting[rows], levels=levels[::3], colors="w", linewidths=0.5)
    fig.colorbar(filled, ax=ax, label="E[T]")
    ax.set_xlabel("viewing angle phi [rad]")
    ax.set_ylabel("distance r")
    ax.set_xticks([-np.pi, -np.pi / 2, 0, np.pi / 2, np.pi], ["-pi", "-pi/2", "0", "pi/2", "pi"])
    ax.set_title(f"Fig. 5: expected hitting time E[T] (backward Kolmogorov)\n{title}", fontsize=9)
    _save(fig, folder / f"fig5_hitting_time{suffix}.png")


if __name__ == "__main__":
    main()
