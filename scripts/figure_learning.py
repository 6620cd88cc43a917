"""Learning curve of a training run: evaluation mean return against env steps and wall time.

    python scripts/figure_learning.py runs/ppo-patch-s0 [--out docs/figures/learning_patch.png]
        [--hjb] [--reference "LABEL=-16.4"] [--force]

Reads ``<run>/eval/evaluations.npz`` (written by the trainer's evaluation callback: the
returns of the same seeded evaluation episodes at every evaluation) and draws the mean
return with its standard error over the episodes.

``--hjb`` runs the blind HJB agent on those same episodes (the run's evaluation env: seed
``seed + 1_000_000``, sub-environment ``i`` seeded ``+ i``, each one's first episode, the
env's default ``dt``) and draws its mean return. The difference of the two means is
paired (same episodes), but its standard error cannot be had from the file, which lists
the returns in the order the episodes ended, not by sub-environment: the band is the
spread over episodes, far wider than the paired error of a difference.

The wall-time panel places each evaluation by interpolating the run's recorded (steps,
wall time) pairs: the checkpoint sidecars ``checkpoints/ppo_<n>_steps.json`` and the
final ``model.json``; it is left out when the run recorded none. ``--reference
LABEL=RETURN`` adds a horizontal line (e.g. another agent's mean return on the same
evaluation episodes).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from auv_gym.io import write_atomic  # noqa: E402


def load_curve(run: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(timesteps, mean return, standard error)`` of every evaluation, each ``(n_evals,)``."""
    with np.load(run / "eval" / "evaluations.npz") as data:
        steps = np.asarray(data["timesteps"], dtype=np.float64)
        results = np.asarray(data["results"], dtype=np.float64)  # (n_evals, n_episodes)
    if steps.size == 0 or results.shape[0] != steps.size:
        raise ValueError(f"{run}/eval/evaluations.npz holds no evaluations")
    n = results.shape[1]
    se = results.std(axis=1, ddof=1) / np.sqrt(n) if n > 1 else np.zeros(steps.size)
    return steps, results.mean(axis=1), se


def wall_clock(run: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """Recorded ``(steps, wall seconds)`` pairs, from (0, 0), sorted; ``None`` if none."""
    pairs = {0.0: 0.0}
    for path in sorted((run / "checkpoints").glob("ppo_*_steps.json")):
        meta = json.loads(path.read_text(encoding="utf-8"))
        if meta.get("wall_time_s") is not None:
            pairs[float(meta["num_timesteps"])] = float(meta["wall_time_s"])
    final = run / "model.json"
    if final.is_file():
        rec = json.loads(final.read_text(encoding="utf-8"))
        if rec.get("wall_time_s") is not None:
            pairs[float(rec["total_timesteps"])] = float(rec["wall_time_s"])
    if len(pairs) < 2:
        return None
    steps = np.array(sorted(pairs))
    return steps, np.array([pairs[s] for s in steps])


def parse_reference(text: str) -> tuple[str, float]:
    """``"LABEL=RETURN"`` as ``(label, return)``."""
    label, sep, value = text.rpartition("=")
    try:
        number = float(value)
    except ValueError:
        number = float("nan")
    if not sep or not label.strip() or not np.isfinite(number):
        raise argparse.ArgumentTypeError(f"expected LABEL=RETURN (a finite number); got {text!r}")
    return label.strip(), number


def hjb_returns(run: Path) -> np.ndarray:
    """The blind HJB agent's return on each of the run's evaluation episodes, ``(n,)``."""
    from auv_gym.config import AUVConfig
    from auv_gym.envs.vector import AUVWaypointVectorEnv
    from baselines.hjb_agent import HJBAgent
    from baselines.training.envs import eval_env_kwargs

    meta = json.loads((run / "args.json").read_text(encoding="utf-8"))
    cfg = AUVConfig(**eval_env_kwargs(meta["hyperparams"]["env_kwargs"]))
    n = int(meta["args"]["eval_envs"])
    env = AUVWaypointVectorEnv(n, config=cfg)
    obs, _ = env.reset(seed=int(meta["args"]["seed"]) + 1_000_000)
    agent = HJBAgent.from_config(cfg)
    total, done = np.zeros(n), np.zeros(n, dtype=bool)
    while not done.all():
        obs, reward, terminated, truncated, _ = env.step(agent.predict(obs)[0])
        total += np.where(done, 0.0, reward)
        done |= terminated | truncated
    return total


def draw(run: Path, references: list[tuple[str, float]], hjb: bool = False) -> plt.Figure:
    steps, mean, se = load_curve(run)
    if hjb:
        references = [("blind HJB, same episodes", float(hjb_returns(run).mean())), *references]
    clock = wall_clock(run)
    panels = 2 if clock is not None else 1
    fig, axes = plt.subplots(1, panels, figsize=(5.2 * panels, 4.1), sharey=True, squeeze=False)
    xs = [(steps / 1e6, "env steps (millions)")]
    if clock is not None:
        xs.append((np.interp(steps, *clock) / 60.0, "wall time (minutes)"))
    lo = np.percentile(mean - se, 10)  # the early, far-off evaluations would squash the rest
    for ax, (x, label) in zip(axes[0], xs, strict=True):
        ax.fill_between(x, mean - se, mean + se, color="tab:blue", alpha=0.25, lw=0)
        ax.plot(
            x, mean, color="tab:blue", lw=1.2, label="PPO (deterministic), ± 1 SE over episodes"
        )
        for (name, value), color in zip(references, ("k", "tab:red", "tab:green"), strict=False):
            ax.axhline(value, color=color, ls="--", lw=1.0, label=name)
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
    top = max([float((mean + se).max())] + [v for _, v in references])
    bottom = min([float(lo)] + [v for _, v in references])
    pad = 0.1 * (top - bottom) or 1.0
    axes[0][0].set_ylim(bottom - pad, top + pad)
    axes[0][0].set_ylabel("evaluation mean return")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=8, loc="lower center", ncol=len(labels), frameon=False)
    n_eps = np.load(run / "eval" / "evaluations.npz")["results"].shape[1]
    fig.suptitle(
        f"{run.name}: {n_eps} seeded evaluation episodes per point; final {mean[-1]:.3f}, "
        f"best {mean.max():.3f}",
        fontsize=9,
    )
    fig.tight_layout(rect=(0.0, 0.06, 1.0, 1.0))
    return fig


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path, help="training run folder (holds eval/evaluations.npz)")
    ap.add_argument("--out", type=Path, default=None,
                    help="PNG to write (default docs/figures/learning_<setting>.png)")  # fmt: skip
    ap.add_argument("--reference", type=parse_reference, action="append", default=[],
                    help="LABEL=RETURN: a horizontal reference line (repeatable)")  # fmt: skip
    ap.add_argument("--hjb", action="store_true",
                    help="add the blind HJB agent on the same evaluation episodes (paired)")  # fmt: skip
    ap.add_argument("--force", action="store_true", help="overwrite an existing PNG")
    args = ap.parse_args()
    out = args.out
    try:
        if out is None:
            meta = json.loads((args.run / "args.json").read_text(encoding="utf-8"))
            out = Path("docs/figures") / f"learning_{meta['args']['setting']}.png"
        if out.exists() and not args.force:
            raise ValueError(f"{out} exists; pass --force to overwrite it")
        fig = draw(args.run, args.reference, hjb=args.hjb)
    except (OSError, KeyError, ValueError) as exc:  # a missing or damaged run: a usage error
        print(f"{ap.prog}: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    out.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(out, lambda fh: fig.savefig(fh, dpi=130, format="png"))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
