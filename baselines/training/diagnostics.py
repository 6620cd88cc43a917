"""Diagnostics of an off-policy learner (SAC, TD3, TQC, CrossQ) read from its replay buffer.

:class:`OffPolicyDiagnostics` is a callback that, every ``freq`` env steps, records:

- the entropy coefficient ``alpha`` (SAC / TQC / CrossQ; ``nan`` for TD3), the policy's
  entropy estimate ``-E[log pi(a|s)]`` on buffered states, the mean ``|u|`` of its
  deterministic action and the fraction of that action that is saturated (``|u| > 0.95``);
- the critic's estimate ``Q(s, a)`` of recent buffered transitions against their
  discounted Monte Carlo return (:func:`discounted_returns`), separately for transitions
  whose episode ended by termination (the exact return of the behaviour policy) and for
  those that ended by the time limit (the return to the limit plus a tail of the episode's
  own mean reward continued for ever, the value SB3's time-limit bootstrap aims at);
- how the buffer's recent episodes ended (terminated or truncated) and the per-component
  range, mean and spread of the buffered observations.

The pure helpers (:func:`buffer_columns`, :func:`discounted_returns`) take NumPy arrays and
are what the tests check against brute force.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from auv_gym.io import write_text_atomic

#: A deterministic action with ``|u|`` above this counts as saturated.
SATURATED = 0.95


def buffer_order(pos: int, full: bool, size: int) -> np.ndarray:
    """Row indices of a circular buffer of ``size`` rows in the order they were written
    (oldest first): ``pos .. size-1, 0 .. pos-1`` once ``full``, else ``0 .. pos-1``."""
    if not full:
        return np.arange(pos)
    return np.concatenate((np.arange(pos, size), np.arange(pos)))


def discounted_returns(
    rewards: np.ndarray, dones: np.ndarray, gamma: float, tail: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Discounted return-to-go of one chronological stream of transitions.

    ``rewards``, ``dones`` are ``(T,)``; ``dones[t]`` marks the last transition of an
    episode; ``tail[t]`` (default 0) is the value added, discounted once more, after an
    episode's last transition ``t`` (the bootstrap of a truncated episode). Returns
    ``(G, complete)``: ``G[t] = r_t + gamma G[t+1]`` within an episode, and ``complete[t]``
    false for the trailing transitions of an episode still running at the stream's end
    (their ``G`` is ``nan``).
    """
    rewards = np.asarray(rewards, dtype=np.float64)
    dones = np.asarray(dones, dtype=bool)
    if rewards.shape != dones.shape or rewards.ndim != 1:
        raise ValueError(f"rewards and dones must be (T,); got {rewards.shape}, {dones.shape}")
    tails = np.zeros_like(rewards) if tail is None else np.asarray(tail, dtype=np.float64)
    out = np.full(rewards.shape, np.nan)
    g, running = math.nan, True
    for t in range(rewards.size - 1, -1, -1):
        if dones[t]:
            g, running = tails[t], False
        if not running:
            g = rewards[t] + gamma * g
            out[t] = g
    return out, ~np.isnan(out)


def episode_ends(dones: np.ndarray) -> np.ndarray:
    """For each transition of a chronological ``dones`` stream, the index of its episode's
    last transition (``-1`` while that episode is still running at the stream's end)."""
    dones = np.asarray(dones, dtype=bool)
    out = np.full(dones.shape, -1, dtype=np.int64)
    end = -1
    for t in range(dones.size - 1, -1, -1):
        if dones[t]:
            end = t
        out[t] = end
    return out


def buffer_columns(buffer: Any, window: int) -> list[dict[str, np.ndarray]]:
    """The newest ``window`` rows of each env column of an SB3 replay buffer, oldest first:
    ``obs``, ``actions``, ``rewards``, ``dones``, ``timeouts`` per column."""
    order = buffer_order(int(buffer.pos), bool(buffer.full), int(buffer.buffer_size))[-window:]
    cols = []
    for e in range(buffer.n_envs):
        cols.append({
            "obs": buffer.observations[order, e],
            "actions": buffer.actions[order, e],
            "rewards": buffer.rewards[order, e],
            "dones": buffer.dones[order, e] > 0.5,
            "timeouts": buffer.timeouts[order, e] > 0.5,
        })  # fmt: skip
    return cols


def monte_carlo_targets(col: dict[str, np.ndarray], gamma: float) -> dict[str, np.ndarray]:
    """Per transition of one column: the MC return ``G``, whether it is ``complete``, its
    episode's end kind (``terminated`` / ``truncated``) and the steps left to that end.

    A truncated episode's tail is its own mean reward continued for ever,
    ``mean(r) / (1 - gamma)``, the value of a policy that keeps paying the same per step.
    """
    dones, rewards = col["dones"], col["rewards"]
    ends = episode_ends(dones)
    tail = np.zeros(rewards.shape)
    start = 0
    for t in np.flatnonzero(dones):
        if col["timeouts"][t]:
            tail[t] = float(np.mean(rewards[start : t + 1])) / (1.0 - gamma)
        start = int(t) + 1
    g, complete = discounted_returns(rewards, dones, gamma, tail)
    safe = np.where(ends >= 0, ends, 0)
    truncated = complete & col["timeouts"][safe]
    return {"G": g, "complete": complete, "truncated": truncated,
            "terminated": complete & ~truncated, "steps_left": ends - np.arange(ends.size)}  # fmt: skip


class OffPolicyDiagnostics(BaseCallback):
    """Every ``freq`` env steps, one row of the quantities in the module docstring, written
    to ``path`` (CSV, atomically) when given; rows are also kept in :attr:`rows`.

    ``window``: newest buffer rows per env column the Q-vs-MC comparison reads;
    ``sample``: buffered states the policy statistics are averaged over.
    """

    def __init__(
        self, freq: int, path: str | Path | None = None, window: int = 20_000, sample: int = 4096
    ) -> None:
        super().__init__(verbose=0)
        self.freq, self.path, self.window, self.sample = int(freq), path, int(window), int(sample)
        self.rows: list[dict[str, float]] = []
        self._next = self.freq
        self._rng = np.random.default_rng(0)

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next += self.freq
            self.rows.append(self.measure())
            if self.path is not None:
                write_text_atomic(self.path, rows_to_csv(self.rows))
        return True

    def measure(self) -> dict[str, float]:
        """One row of diagnostics of the model's current state."""
        model: Any = self.model  # an off-policy model: it has a replay buffer
        cols = buffer_columns(model.replay_buffer, self.window)
        obs = np.concatenate([c["obs"] for c in cols])
        row: dict[str, float] = {"timesteps": float(self.num_timesteps)}
        vn = model.get_vec_normalize_env()
        net: Any = vn.normalize_obs if vn is not None else (lambda o: o)  # what the nets see
        row.update(_policy_stats(model, net(obs), self._rng, self.sample))
        row.update(_q_vs_mc(model, cols, net))
        row.update(action_gap(model, net(obs[self._rng.choice(obs.shape[0], 512)])))
        stats = {"min": obs.min(axis=0), "max": obs.max(axis=0), "mean": obs.mean(axis=0),
                 "std": obs.std(axis=0)}  # fmt: skip
        for i in range(obs.shape[1]):
            row.update({f"obs{i}_{k}": v[i] for k, v in stats.items()})
        return {k: float(v) for k, v in row.items()}


def entropy_coef(model: Any) -> float:
    """``alpha`` of an SB3 / sb3-contrib entropy-regularised model (``nan`` without one)."""
    log = getattr(model, "log_ent_coef", None)
    if log is not None:
        return float(th.exp(log.detach()).item())
    tensor = getattr(model, "ent_coef_tensor", None)
    return float(tensor.item()) if tensor is not None else math.nan


def _policy_stats(
    model: Any, obs: np.ndarray, rng: np.random.Generator, n: int
) -> dict[str, float]:
    idx = rng.choice(obs.shape[0], size=min(n, obs.shape[0]), replace=False)
    x = th.as_tensor(obs[idx], dtype=th.float32)
    actor = model.policy.actor
    sac_like = hasattr(actor, "action_log_prob")
    with th.no_grad():
        u = (actor(x, deterministic=True) if sac_like else actor(x)).numpy().ravel()
        ent = -float(actor.action_log_prob(x)[1].mean()) if sac_like else math.nan
    return {"ent_coef": entropy_coef(model), "entropy": ent,
            "mean_abs_u": float(np.abs(u).mean()), "saturated": float((np.abs(u) > SATURATED).mean())}  # fmt: skip


def _critic_q(model: Any, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """The critic's ``Q(s, a)`` as the learner's target uses it: the min over heads
    (SAC / TD3 / CrossQ twins; TQC: over its critics' quantile means)."""
    return _critic_heads(model, obs, actions).min(axis=0)


def _critic_heads(model: Any, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """Each critic head's ``Q(s, a)``, ``(n_heads, B)`` (TQC: each critic's quantile mean)."""
    x = th.as_tensor(obs, dtype=th.float32)
    a = th.as_tensor(actions, dtype=th.float32)
    with th.no_grad():
        out = model.critic(x, a) if hasattr(model, "critic") else model.policy.critic(x, a)
        if isinstance(out, (tuple, list)):
            return th.cat(out, dim=1).T.numpy()
        return out.mean(dim=2).T.numpy()  # TQC: (B, n_critics, n_quantiles)


def action_gap(model: Any, obs: np.ndarray, n_actions: int = 21) -> dict[str, float]:
    """How well the critic ranks actions: on states ``obs`` (as the networks see them),
    ``q_gap`` = mean over states of ``max_a Q - min_a Q`` over ``n_actions`` actions in
    ``[-1, 1]`` (``Q`` = min over heads), ``head_spread`` = mean ``|Q_1 - Q_2|`` between
    the first two heads at the same grid, and ``rank_agree``: the fraction of states where
    the two heads' best actions on the grid lie on the same side of 0."""
    grid = np.linspace(-1.0, 1.0, n_actions, dtype=np.float32)
    b = obs.shape[0]
    heads = _critic_heads(model, np.repeat(obs, n_actions, axis=0), np.tile(grid, b)[:, None])
    q = heads.reshape(heads.shape[0], b, n_actions)  # (heads, states, actions)
    qmin = q.min(axis=0)
    best = grid[q.argmax(axis=2)]  # (heads, states)
    return {"q_gap": float((qmin.max(axis=1) - qmin.min(axis=1)).mean()),
            "head_spread": float(np.abs(q[0] - q[1]).mean()) if q.shape[0] > 1 else math.nan,
            "rank_agree": float((np.sign(best[0]) == np.sign(best[-1])).mean())}  # fmt: skip


def _q_vs_mc(model: Any, cols: Sequence[dict[str, np.ndarray]], net: Any) -> dict[str, float]:
    gamma = float(model.gamma)
    qs, gs, kinds, ends = [], [], [], {"terminated": 0, "truncated": 0}
    for c in cols:
        mc = monte_carlo_targets(c, gamma)
        ok = mc["complete"]
        if ok.any():
            qs.append(_critic_q(model, net(c["obs"][ok]), c["actions"][ok]))
            gs.append(mc["G"][ok])
            kinds.append(mc["truncated"][ok])
        ends["terminated"] += int((c["dones"] & ~c["timeouts"]).sum())
        ends["truncated"] += int((c["dones"] & c["timeouts"]).sum())
    row: dict[str, float] = {"episodes_terminated": ends["terminated"],
                             "episodes_truncated": ends["truncated"]}  # fmt: skip
    q = np.concatenate(qs) if qs else np.zeros(0)
    g = np.concatenate(gs) if gs else np.zeros(0)
    trunc = np.concatenate(kinds) if kinds else np.zeros(0, dtype=bool)
    for name, m in (("term", ~trunc), ("trunc", trunc)):
        row[f"q_{name}"] = float(q[m].mean()) if m.any() else math.nan
        row[f"mc_{name}"] = float(g[m].mean()) if m.any() else math.nan
        row[f"n_{name}"] = float(m.sum())
    return row


def rows_to_csv(rows: Sequence[dict[str, float]]) -> str:
    """Rows (same keys) as CSV text with a header."""
    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    return buf.getvalue()
