"""Scoring learned ``AUVInformative-v0`` agents on the fixed suite missions (issue 19).

- :class:`PolicyAgent` -- an SB3 model (or any ``obs -> action`` callable) as an
  :func:`~baselines.informative.evaluate.rollout` agent, acting on the env's own flat
  observation (the scored env is never wrapped or shaped);
- :func:`score` -- the benchmark's normalisation on a mission: 0 is the paper's decoupled
  method's mean delivered information, 1 the suite's strongest baseline's (greedy);
- :func:`seed_statistics` -- IQM (and mean) over seeds x missions with rliable's stratified
  bootstrap, and ``P(X > paper)``;
- :func:`load_curves` -- the learning curve of a run from its TensorBoard events: the
  training episodes' (unshaped) return and the seeded evaluations against env steps and
  wall time.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from baselines.informative.paths import FloatArray


class PolicyAgent:
    """``act(env, obs)`` = ``policy(obs)`` clipped to ``[-1, 1]``, shape ``(n, 1)``.

    ``policy`` is an SB3 model (its deterministic ``predict``) or a callable ``obs -> u``.
    """

    def __init__(self, policy: Any) -> None:
        if hasattr(policy, "predict"):
            self._fn: Callable[[Any], Any] = lambda o: policy.predict(o, deterministic=True)[0]
        elif callable(policy):
            self._fn = policy
        else:
            raise TypeError(f"policy must be an SB3 model or a callable; got {policy!r}")

    def reset(self, i: int) -> None:
        """Nothing to reset: the policy is a feedback of the observation."""

    def act(self, env: Any, obs: Any) -> np.ndarray:
        u = np.asarray(self._fn(obs), dtype=np.float32).reshape(env.num_envs, 1)
        return np.clip(u, -1.0, 1.0)


class BlockAgent:
    """Several policies in one vector env: sub-envs ``[k b, (k + 1) b)`` are policy ``k``'s
    (``b = block``), so one env step serves every policy (an env step at a few dozen
    sub-envs costs about what one at 16 does); the seeds repeat per block (common noise)."""

    def __init__(self, policies: Sequence[Any], block: int) -> None:
        self.agents = [PolicyAgent(p) for p in policies]
        self.block = int(block)

    def reset(self, i: int) -> None:
        """Nothing to reset (feedback policies)."""

    def act(self, env: Any, obs: Any) -> np.ndarray:
        b = self.block

        class _Block:
            num_envs = b

        return np.concatenate(
            [a.act(_Block, obs[k * b : (k + 1) * b]) for k, a in enumerate(self.agents)]
        )


def score(delivered: FloatArray | float, paper: float, best: float) -> FloatArray:
    """``(delivered - paper) / (best - paper)``: 0 = the paper's method, 1 = the strongest
    baseline (``best > paper`` required)."""
    if not best > paper:
        raise ValueError(f"best ({best}) must exceed paper ({paper}) to normalise a score")
    return (np.asarray(delivered, dtype=np.float64) - paper) / (best - paper)


def seed_statistics(
    scores: np.ndarray, reference: np.ndarray, *, seed: int = 0, reps: int = 2000
) -> dict[str, Any]:
    """Over a ``(n_seeds, n_missions)`` score matrix: rliable's IQM, mean and median with
    95 % stratified-bootstrap intervals (seeds resampled within each mission), and
    ``P(X > reference)`` (``reference``: ``(n_ref, n_missions)``) with its interval."""
    from baselines.aggregate.compute import (
        aggregate_metrics,
        interval_estimates,
        pairwise_improvement,
    )

    x = np.asarray(scores, dtype=np.float64)
    y = np.asarray(reference, dtype=np.float64)
    points, cis = interval_estimates({"x": x}, aggregate_metrics, seed, reps, 0.95)
    out: dict[str, Any] = {"n_seeds": int(x.shape[0]), "n_missions": int(x.shape[1])}
    for k, name in enumerate(("median", "iqm", "mean")):
        out[name] = {"estimate": float(points["x"][k]),
                     "ci": [float(cis["x"][0][k]), float(cis["x"][1][k])]}  # fmt: skip

    def poi(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return pairwise_improvement(a, b)

    p_pt, p_ci = interval_estimates({"x": (x, y)}, poi, seed + 1, reps, 0.95)
    out["p_better_than_reference"] = {"estimate": float(p_pt["x"][0]),
                                      "ci": [float(p_ci["x"][0][0]), float(p_ci["x"][1][0])]}  # fmt: skip
    return out


def paired_difference(a: Sequence[float], b: Sequence[float]) -> dict[str, float]:
    """Mean of ``a - b`` over paired episodes (common noise) with its standard error."""
    d = np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)
    se = float(d.std(ddof=1) / np.sqrt(d.size)) if d.size > 1 else float("nan")
    return {"mean": float(d.mean()), "se": se, "n": int(d.size)}


#: TensorBoard tags of a run's curves: training episodes' return (the env's own reward:
#: the monitor sits inside the shaping) and the seeded evaluation at the default ``dt``.
CURVE_TAGS = {"train_return": "rollout/ep_rew_mean", "eval_return": "eval/mean_reward"}


def load_curves(run_dir: Path) -> dict[str, np.ndarray]:
    """``{name: (k, 3) array of (env steps, wall seconds, value)}`` for each of
    :data:`CURVE_TAGS` found in ``run_dir/tb``; wall seconds count from the run's
    ``args.json`` (written just before training starts)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = sorted((run_dir / "tb").rglob("events.out.tfevents.*"))
    if not events:
        raise FileNotFoundError(f"{run_dir / 'tb'}: no TensorBoard events")
    rows: dict[str, list[tuple[float, float, float]]] = {k: [] for k in CURVE_TAGS}
    for ev in events:
        acc = EventAccumulator(str(ev))
        acc.Reload()
        tags = set(acc.Tags().get("scalars", []))
        for name, tag in CURVE_TAGS.items():
            if tag in tags:
                for e in acc.Scalars(tag):
                    rows[name].append((float(e.step), float(e.wall_time), float(e.value)))
    start = run_dir / "args.json"
    starts = [r[1] for v in rows.values() for r in v]
    t0 = start.stat().st_mtime if start.is_file() else min(starts, default=0.0)
    return {
        k: np.array(sorted((s, w - t0, x) for s, w, x in v)).reshape(-1, 3) for k, v in rows.items()
    }
