"""Oracle vs blind HJB in one current field: docs/figures/oracle_vs_blind.png.

The first ``--legs`` legs of a shipped SA mission in the strong-current tier (GP currents,
RMS 0.8 v, sigma 0.05), with the mission's fixed current placement (episode 0's, as in
``auv-gym evaluate``) and ``--episodes`` episodes of common noise: the same seeds for both
agents, so each pair of trajectories meets the same start heading and Wiener increments.
The current is drawn as streamlines coloured by speed, the waypoints as dashed circles of
radius delta (as the env's renderer draws them).

    python scripts/figure_oracle.py                      # -> docs/figures/oracle_vs_blind.png
    python scripts/figure_oracle.py --mission sa_paper_s1 --legs 3 --out /tmp/o.png
"""

from __future__ import annotations

import argparse
import io
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from auv_gym.config import AUVConfig  # noqa: E402
from auv_gym.io import write_atomic  # noqa: E402
from baselines.evaluation import (  # noqa: E402
    STRONG_CURRENTS,
    Agent,
    episode0_placements,
    episode_seeds,
    leading_legs,
    run_batch,
    shipped_missions,
)

COLORS = {"HJB": "tab:blue", "oracle": "tab:orange"}
LABELS = {"HJB": "blind HJB (paper)", "oracle": "oracle (world-frame HJB, true current)"}


def rollouts(mission: str, legs: int, episodes: int, seed: int) -> dict[str, Any]:
    """Both agents' tracks and costs on the cut mission, and its placement and config."""
    cut = leading_legs({mission: shipped_missions()[mission]}, legs)
    (name, source), = cut.items()  # fmt: skip
    wp = np.asarray(source.waypoints)
    cfg = STRONG_CURRENTS.config(AUVConfig())
    place = episode0_placements(cfg, {name: wp}, seed)[name]
    seeds = episode_seeds(seed, name, episodes)
    out: dict[str, Any] = {"name": name, "waypoints": wp, "config": cfg, "placement": place}
    for agent in (Agent.hjb(), Agent.oracle()):
        acfg = agent.env_config(cfg)
        run = run_batch(agent.build(acfg), acfg, [wp] * episodes, seeds,
                        track=range(episodes), stride=5, placements=[place] * episodes)  # fmt: skip
        out[agent.name] = {"tracks": run.tracks, "cost": run.metrics.cost.copy()}
    return out


def draw(data: dict[str, Any], shown: int, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.patches as mpatches
    import matplotlib.pyplot as plt

    from auv_gym.currents import CurrentBank

    wp, cfg, place = data["waypoints"], data["config"], data["placement"]
    tracks = [t[:, :2] for a in COLORS for t in data[a]["tracks"].values()]
    pts = np.concatenate([wp, *tracks])
    lo, hi = pts.min(axis=0) - 0.15, pts.max(axis=0) + 0.15
    xs, ys = np.linspace(lo[0], hi[0], 80), np.linspace(lo[1], hi[1], 80)
    cx, cy = CurrentBank.from_config(cfg).grid_velocity(place[0], place[1:3], place[3], xs, ys)
    cx, cy = np.asarray(cx), np.asarray(cy)
    speed = np.hypot(cx, cy) / cfg.v
    fig, ax = plt.subplots(figsize=(9.0, 5.6))
    mesh = ax.imshow(speed, origin="lower", extent=(xs[0], xs[-1], ys[0], ys[-1]),
                     cmap="Blues", vmin=0.0, vmax=2.5, alpha=0.6, interpolation="bilinear",
                     aspect="auto", zorder=0)  # fmt: skip
    ax.streamplot(xs, ys, cx, cy, color="0.35", density=1.4, linewidth=0.5, arrowsize=0.7,
                  zorder=1)  # fmt: skip
    fig.colorbar(mesh, ax=ax, fraction=0.03, pad=0.02, label="current speed / vehicle speed")
    for j, (px, py) in enumerate(wp):
        ax.add_patch(mpatches.Circle((px, py), cfg.delta, fill=False, ls="--", color="tab:red",
                                     lw=1.2, zorder=3))  # fmt: skip
        ax.annotate(str(j), (px, py), textcoords="offset points", xytext=(9, 9), fontsize=10,
                    color="tab:red", weight="bold", zorder=6,
                    bbox={"boxstyle": "circle,pad=0.15", "fc": "white", "ec": "tab:red"})  # fmt: skip
    ax.plot(wp[:, 0], wp[:, 1], ":", color="tab:red", lw=0.8, zorder=2)
    diff = data["oracle"]["cost"] - data["HJB"]["cost"]
    for agent, color in COLORS.items():
        cost = data[agent]["cost"]
        label = (f"{LABELS[agent]}: cost {cost.mean():.2f} ± "
                 f"{cost.std(ddof=1) / np.sqrt(cost.size):.2f}")  # fmt: skip
        for e in range(shown):
            t = data[agent]["tracks"][e]
            ax.plot(t[:, 0], t[:, 1], color=color, lw=1.1, alpha=0.85, zorder=4,
                    label=label if e == 0 else None)  # fmt: skip
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (map units, degrees of longitude)")
    ax.set_ylabel("y (map units, degrees of latitude)")
    se = diff.std(ddof=1) / np.sqrt(diff.size)
    ax.set_title(
        f"Mission {data['name']}, strong GP currents (RMS 0.8 v), σ = {cfg.sigma:g}: "
        f"{shown} episodes per agent, same noise per pair\n"
        f"paired cost difference oracle − HJB = {diff.mean():.2f} ± {se:.2f} (SE, "
        f"{diff.size} episodes); waypoints 0 → {len(wp) - 1}, dashed: the δ-ball",
        fontsize=9.5,
    )
    ax.legend(loc="best", fontsize=8, framealpha=0.9)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, bbox_inches="tight")
    plt.close(fig)
    write_atomic(path, lambda fh: fh.write(_palette_png(buf.getvalue())))


def _palette_png(data: bytes) -> bytes:
    """The PNG with a 256-colour palette (a third of the size; the figure has few hues)."""
    from PIL import Image

    with Image.open(io.BytesIO(data)) as img:
        out = io.BytesIO()
        img.convert("RGB").quantize(256, dither=Image.Dither.NONE).save(out, "PNG", optimize=True)
    return out.getvalue()


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--mission", default="sa_paper_s0", help="a shipped SA mission")
    p.add_argument("--legs", type=int, default=2, help="its first legs to fly")
    p.add_argument("--episodes", type=int, default=32, help="episodes per agent (the costs)")
    p.add_argument("--shown", type=int, default=4, help="trajectories drawn per agent")
    p.add_argument("--seed", type=int, default=0, help="the evaluation seed (CRN)")
    p.add_argument("--out", default=str(ROOT / "docs" / "figures" / "oracle_vs_blind.png"))
    args = p.parse_args(argv)
    data = rollouts(args.mission, args.legs, args.episodes, args.seed)
    draw(data, min(args.shown, args.episodes), Path(args.out))
    for a in COLORS:
        print(f"{a}: mean cost {data[a]['cost'].mean():.3f} over {args.episodes} episodes")
    print(f"figure written to {args.out}")


if __name__ == "__main__":
    main()
