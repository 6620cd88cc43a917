"""Learning curves of training runs: evaluation mean return against env steps and wall time.

    python scripts/figure_learning.py runs/ppo-patch-s0 [--out docs/figures/learning_patch.png]
        [--hjb] [--reference "LABEL=-16.4"] [--force]
    python scripts/figure_learning.py runs/multiseed/*-paper-s* --out-dir docs/figures/curves
        [--band minmax|se] [--reference "LABEL=-16.4"] [--force]

Several runs (or ``--out-dir``): the runs are grouped by (algorithm, preset) and each
group's mean over seeds is drawn with a band (min-max over seeds by default, or ``--band
se``: +- 1 standard error over seeds), every seed as a thin line, against env steps and
against the mean wall time at each evaluation step; one PNG per preset
(``learning_<preset>.png``) and one CSV per group with the per-seed curves
(``learning_<algo>_<preset>.csv``). Seeds that did not evaluate at the same steps are
interpolated onto their common range (flagged in the CSV and the legend); see
:mod:`baselines.aggregate.curves`.

One run:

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
wall time) pairs: the checkpoint sidecars ``checkpoints/<algo>_<n>_steps.json``,
``eval/best_model.json`` and the final ``model.json``; it is left out when the run
recorded none. ``--reference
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
from baselines.aggregate.curves import BANDS, load_curve, wall_clock, write_curves  # noqa: E402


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


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", type=Path, nargs="+",
                    help="training run folders (each holds eval/evaluations.npz, args.json)")  # fmt: skip
    ap.add_argument("--out", type=Path, default=None,
                    help="one run: PNG to write (default docs/figures/learning_<preset>.png)")  # fmt: skip
    ap.add_argument("--out-dir", type=Path, default=None,
                    help="several runs: folder for one PNG per preset and one CSV per group")  # fmt: skip
    ap.add_argument("--band", choices=BANDS, default="minmax",
                    help="several runs: the band over seeds (default %(default)s)")  # fmt: skip
    ap.add_argument("--reference", type=parse_reference, action="append", default=[],
                    help="LABEL=RETURN: a horizontal reference line (repeatable)")  # fmt: skip
    ap.add_argument("--hjb", action="store_true",
                    help="one run: add the blind HJB agent on the same evaluation episodes")  # fmt: skip
    ap.add_argument("--force", action="store_true", help="overwrite existing outputs")
    return ap


def one_run(args: argparse.Namespace) -> Path:
    """The one-run figure; returns the PNG written."""
    run = args.runs[0]
    out = args.out
    if out is None:
        meta = json.loads((run / "args.json").read_text(encoding="utf-8"))
        out = Path("docs/figures") / f"learning_{meta['args']['preset']}.png"
    if out.exists() and not args.force:
        raise ValueError(f"{out} exists; pass --force to overwrite it")
    fig = draw(run, args.reference, hjb=args.hjb)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(out, lambda fh: fig.savefig(fh, dpi=130, format="png"))
    return out


def several_runs(args: argparse.Namespace) -> list[Path]:
    """The per-preset figures and per-group CSVs; returns the files written."""
    if args.out_dir is None:
        raise ValueError("several runs need --out-dir (one PNG per preset, a CSV per group)")
    if args.out is not None or args.hjb:
        raise ValueError("--out and --hjb are for one run; with several runs use --out-dir")
    paths = write_curves(args.runs, args.out_dir, band=args.band, force=args.force,
                         references=args.reference)  # fmt: skip
    return sorted(paths.values())


def main(argv: list[str] | None = None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    try:
        single = len(args.runs) == 1 and args.out_dir is None
        written = [one_run(args)] if single else several_runs(args)
    except (OSError, KeyError, ValueError) as exc:  # a missing or damaged run: a usage error
        print(f"{ap.prog}: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    for path in written:
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
