"""DAgger from the world-frame oracle into an SB3 PPO MLP on the ``patch`` observation.

Round 0 is behaviour cloning: the expert flies the pool's missions (:mod:`.pool`) and every
``stride``-th visited state is labelled with its action. In round ``r >= 1`` the learner
(the policy after ``r`` fits) flies them and the expert labels the states *the learner*
visits (Ross et al. 2011, ``beta_0 = 1``, ``beta_r = 0``); the labelled sets are aggregated
and the actor is refitted on all of them. A last collection measures the final learner
(its cost and reach on the training missions, and its disagreement with the expert) and is
not trained on. Every collection meets fresh episode seeds (:func:`.pool.derived_seeds`).

The learner is the actor of a ``stable_baselines3.PPO`` ``MlpPolicy`` (the PPO-patch
presets' ``net_arch``), fitted by regression of its mean action on the expert's action.
The loss is the squared error, one-sided where the label is at the bound ``|u| = 1`` (a
mean beyond the bound on the label's side acts the same: SB3 clips), so the saved model is
an ordinary PPO zip that ``auv-gym score`` and :func:`auv_gym.benchmark.evaluate` load.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, cast

import numpy as np

from auv_gym.config import AUVConfig
from auv_gym.envs.vector import AUVWaypointVectorEnv
from auv_gym.envs.waypoint import AUVWaypointEnv
from auv_gym.validation import check_range
from baselines.oracle import HJBOracleAgent
from baselines.training.pool import (
    TierPool,
    check_seeds,
    derived_seeds,
    draw_pool,
    training_config,
)

#: Columns of one labelled state.
STATE_FIELDS = ("x", "y", "heading", "target", "env", "step")


@dataclass(frozen=True)
class DaggerConfig:
    """The DAgger run's parameters (all recorded beside the model)."""

    tiers: tuple[str, ...] = ("calm", "currents", "strong")
    pool_sizes: tuple[int, ...] = (6, 20, 20)
    episodes: int = 2
    rounds: int = 3
    waypoints: int = 5
    dt: float = 0.05
    max_steps: int = 1200
    stride: int = 2
    obs: Mapping[str, Any] = field(default_factory=lambda: {"patch_size": 5, "patch_spacing": 0.1})
    net_arch: tuple[int, ...] = (128, 128)
    learning_rate: float = 1e-3
    batch_size: int = 512
    grad_steps: int = 2000
    oracle_h: float | None = 0.05
    #: Per training tier, single-leg missions added (group ``<tier>-leg``; ``()``: none),
    #: flown with the suite's leg-track time limit ``leg_max_time``.
    leg_pool_sizes: tuple[int, ...] = ()
    leg_max_time: float = 240.0

    def __post_init__(self) -> None:
        if len(self.tiers) != len(self.pool_sizes) or not self.tiers:
            raise ValueError("pool_sizes must give one pool size per training tier")
        if self.leg_pool_sizes and len(self.leg_pool_sizes) != len(self.tiers):
            raise ValueError("leg_pool_sizes must give one size per training tier (or none)")
        for name in ("episodes", "rounds", "waypoints", "max_steps", "stride", "batch_size"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1; got {getattr(self, name)!r}")
        if self.oracle_h is not None:  # the world solver's range, checked before any solve
            delta = min(self.env_config(t).delta for t in self.tiers)
            check_range("oracle_h", self.oracle_h, 0.0, delta, lo_open=True, hi_label="delta")

    def env_config(self, tier: str) -> AUVConfig:
        """The training tier's physics with the patch observation and the training ``dt``;
        ``<tier>-leg``: single legs with the leg track's time limit."""
        base, _, leg = tier.partition("-")
        extra: dict[str, Any] = {"random_mission_waypoints": 2, "max_time": self.leg_max_time} \
            if leg else {"random_mission_waypoints": self.waypoints}  # fmt: skip
        return training_config(base, obs_mode="patch", dt=self.dt, **extra, **dict(self.obs))

    def groups(self) -> dict[str, int]:
        """Each training group (a tier, or ``<tier>-leg``) and its pool size."""
        out = dict(zip(self.tiers, self.pool_sizes, strict=True))
        for t, n in zip(self.tiers, self.leg_pool_sizes, strict=False):
            if n:
                out[f"{t}-leg"] = n
        return out

    def draw_pools(self) -> dict[str, TierPool]:
        """Every group's pool (:func:`baselines.training.pool.draw_pool`)."""
        return {g: draw_pool(self.env_config(g), g, n) for g, n in self.groups().items()}

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["obs"] = dict(self.obs)
        return out


@dataclass
class Labelled:
    """Labelled states: ``obs`` ``(n, d)``, the expert's ``label`` and the ``action`` that
    was flown ``(n,)``, the world ``state`` ``(n, 6)`` (:data:`STATE_FIELDS`)."""

    obs: np.ndarray
    label: np.ndarray
    action: np.ndarray
    state: np.ndarray

    @classmethod
    def concat(cls, parts: Sequence[Labelled]) -> Labelled:
        return cls(*(np.concatenate([getattr(p, k) for p in parts]) for k in
                     ("obs", "label", "action", "state")))  # fmt: skip

    def __len__(self) -> int:
        return int(self.label.shape[0])


@dataclass
class Collection:
    """One collection on one tier: the labelled states and the first episodes' metrics."""

    data: Labelled
    cost: np.ndarray
    reached: np.ndarray
    steps: int


class Learner:
    """The actor of an SB3 PPO ``MlpPolicy``: ``act(obs)`` and ``fit(data, ...)``."""

    def __init__(self, config: AUVConfig, net_arch: Sequence[int], seed: int) -> None:
        import torch
        from stable_baselines3 import PPO

        self.torch = torch
        torch.manual_seed(seed)
        kwargs = {"net_arch": list(net_arch), "log_std_init": -1.0}
        self.model = PPO("MlpPolicy", AUVWaypointEnv(config=config), seed=seed, device="cpu",
                         n_steps=64, batch_size=64, policy_kwargs=kwargs)  # fmt: skip
        self.policy = self.model.policy
        self.params = [*self.policy.mlp_extractor.policy_net.parameters(),
                       *self.policy.action_net.parameters()]  # fmt: skip

    def mean(self, obs: Any) -> Any:
        """The actor's mean action ``(n,)`` (a torch tensor) on observations ``(n, d)``."""
        p = self.policy
        features = cast(Any, p.extract_features(obs, p.pi_features_extractor))
        return p.action_net(p.mlp_extractor.forward_actor(features)).squeeze(-1)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The deterministic action ``(n,)`` (the mean, clipped to ``[-1, 1]`` as SB3 does)."""
        with self.torch.no_grad():
            u = self.mean(self.torch.as_tensor(np.asarray(obs, dtype=np.float32)))
        return np.clip(u.numpy().astype(np.float64), -1.0, 1.0)

    def fit(self, data: Labelled, steps: int, batch: int, lr: float,
            rng: np.random.Generator) -> float:  # fmt: skip
        """``steps`` Adam steps on minibatches of ``data`` drawn by ``rng``; the mean loss
        of the last 10 % of the steps."""
        torch = self.torch
        opt = torch.optim.Adam(self.params, lr=lr)
        obs = torch.as_tensor(data.obs, dtype=torch.float32)
        lab = torch.as_tensor(data.label, dtype=torch.float32)
        self.policy.set_training_mode(True)
        losses = []
        for _ in range(int(steps)):
            idx = torch.as_tensor(rng.integers(0, len(data), size=batch))
            loss = imitation_loss(self.mean(obs[idx]), lab[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
            losses.append(float(loss.detach()))
        self.policy.set_training_mode(False)
        return float(np.mean(losses[-max(1, len(losses) // 10) :]))


def imitation_loss(mean: Any, label: Any) -> Any:
    """Squared error, one-sided at the bounds: beyond ``+1`` for a label ``+1`` (or below
    ``-1`` for ``-1``) costs nothing, since the clipped action is the label."""
    err = mean - label
    err = err.where(~((label >= 1.0) & (err > 0)), err * 0)
    err = err.where(~((label <= -1.0) & (err < 0)), err * 0)
    return (err**2).mean()


def _reset(venv: Any, pool: TierPool, episodes: int, seeds: Sequence[int]) -> np.ndarray:
    missions = [m for m in pool.missions for _ in range(episodes)]
    options: dict[str, Any] = {"missions": missions}
    if pool.placements[0] is not None:
        options["current_placements"] = [p for p in pool.placements for _ in range(episodes)]
    obs, _ = venv.reset(seed=list(seeds), options=options)
    return obs


def collect(
    expert: Any,
    config: AUVConfig,
    pool: TierPool,
    seeds: Sequence[int],
    *,
    learner: Callable[[np.ndarray], np.ndarray] | None,
    episodes: int,
    max_steps: int,
    stride: int,
) -> Collection:
    """Fly every pool mission ``episodes`` times (episode seeds ``seeds``, one per flight)
    with ``learner`` (``None``: the expert) and label every ``stride``-th state of each
    flight's first episode with the expert's action, for at most ``max_steps`` steps."""
    n = len(pool.missions) * episodes
    seeds = check_seeds(seeds, "collection")
    if len(seeds) != n:
        raise ValueError(f"seeds must hold one seed per flight ({n}); got {len(seeds)}")
    venv = AUVWaypointVectorEnv(num_envs=n, config=config)
    obs = _reset(venv, pool, episodes, seeds)
    expert.bind(venv)
    done, cost, reached = np.zeros(n, bool), np.zeros(n), np.zeros(n, np.int64)
    parts: list[Labelled] = []
    step = 0
    while not done.all() and step < max_steps:
        expert.set_active(~done)
        label = np.asarray(expert.predict(obs)[0], dtype=np.float64).reshape(n)
        action = label if learner is None else np.asarray(learner(obs)).reshape(n)
        if step % stride == 0:
            parts.append(_labelled(venv, obs, label, action, np.flatnonzero(~done), step))
        obs, reward, term, trunc, info = venv.step(action.astype(np.float32).reshape(n, 1))
        cost[~done] -= reward[~done]
        reached = np.where(done, reached, info["waypoints_reached"])
        done |= term | trunc
        step += 1
    venv.close()
    legs = np.array([len(m) - 1 for m in pool.missions for _ in range(episodes)])
    return Collection(Labelled.concat(parts), cost, reached == legs, step)


def _labelled(venv: Any, obs: np.ndarray, label: np.ndarray, action: np.ndarray,
              idx: np.ndarray, step: int) -> Labelled:  # fmt: skip
    ws = venv.world_state()
    state = np.stack([ws.x[idx], ws.y[idx], ws.heading[idx], ws.target[idx].astype(np.float64),
                      idx.astype(np.float64), np.full(idx.size, float(step))], axis=1)  # fmt: skip
    return Labelled(obs[idx].astype(np.float32), label[idx], action[idx], state)


def make_expert(cfg: DaggerConfig, cache_dir: Any = None, log: Any = None) -> Any:
    """The labeller: :class:`baselines.oracle.HJBOracleAgent` at ``cfg.oracle_h``, legs on disk."""
    return HJBOracleAgent(h=cfg.oracle_h, cache=True, cache_dir=cache_dir, max_legs=4096, log=log)


@dataclass
class DaggerResult:
    """The learner, the per-round history and the aggregated labelled states per tier."""

    learner: Learner
    history: list[dict[str, Any]]
    data: dict[str, list[Labelled]]
    pools: dict[str, TierPool]
    wall_time_s: float


def _round_rows(r: int, seed: int, got: Mapping[str, Collection], t0: float,
                labels: int) -> list[dict[str, Any]]:  # fmt: skip
    rows = []
    for tier, c in got.items():
        d = c.data
        rows.append({
            "seed": seed, "round": r, "tier": tier, "driver": "expert" if r == 0 else "learner",
            "states": len(d), "labels_total": labels, "steps": c.steps,
            "cost": float(c.cost.mean()), "reached_rate": float(c.reached.mean()),
            "disagreement": float(np.mean(np.abs(d.action - d.label))),
            "wall_time_s": round(time.perf_counter() - t0, 2),
        })  # fmt: skip
    return rows


def run_dagger(
    cfg: DaggerConfig,
    seed: int,
    *,
    expert: Any = None,
    pools: Mapping[str, TierPool] | None = None,
    log: Callable[[str], None] | None = None,
) -> DaggerResult:
    """``cfg.rounds`` fits (round 0 BC, then DAgger) and a last measuring collection."""
    t0 = time.perf_counter()
    say = log or (lambda _s: None)
    expert = make_expert(cfg) if expert is None else expert
    groups = list(cfg.groups())
    configs = {t: cfg.env_config(t) for t in groups}
    pools = dict(pools) if pools is not None else cfg.draw_pools()
    learner = Learner(configs[groups[0]], cfg.net_arch, seed)
    rng = np.random.default_rng(derived_seeds(1, "fit", seed)[0])
    data: dict[str, list[Labelled]] = {t: [] for t in groups}
    history: list[dict[str, Any]] = []
    for r in range(cfg.rounds + 1):
        got = {}
        for t in groups:
            flights = len(pools[t].missions) * cfg.episodes
            got[t] = collect(expert, configs[t], pools[t], derived_seeds(flights, seed, r, t),
                             learner=None if r == 0 else learner.act, episodes=cfg.episodes,
                             max_steps=cfg.max_steps, stride=cfg.stride)  # fmt: skip
            if r < cfg.rounds:
                data[t].append(got[t].data)
        labels = sum(len(d) for parts in data.values() for d in parts)
        rows = _round_rows(r, seed, got, t0, labels)
        if r < cfg.rounds:
            loss = learner.fit(Labelled.concat([d for p in data.values() for d in p]),
                               cfg.grad_steps, cfg.batch_size, cfg.learning_rate, rng)  # fmt: skip
            for row in rows:
                row["fit_loss"] = loss
        history.extend(rows)
        for row in rows:
            say(f"dagger seed {seed} round {r} {row['tier']}: {row['states']} states, cost "
                f"{row['cost']:.2f}, reached {100 * row['reached_rate']:.0f} %, disagreement "
                f"{row['disagreement']:.3f}, {row['wall_time_s']:.0f} s")  # fmt: skip
    return DaggerResult(learner, history, data, pools, time.perf_counter() - t0)
