"""Where a learned ``AUVInformative-v0`` agent stalls near the suite's endpoints (issue 19).

    python scripts/probe_informative_docks.py MODEL.zip [--episodes 8] [--tier informative]
        [--ablate none|patch|patch+map]
    python scripts/probe_informative_docks.py MODEL.zip --training JSON [--episodes 64]
        [--stochastic]

Flies a PPO model on every mission of the package suite's tier (its first ``episodes``
seeds) and prints, per episode: the end reason, the closest approach to the end and when,
the water-path distance there (:func:`baselines.training.geodesic.water_distance`), and
whether the straight line from there to the end crosses land outside the harbours (then a
shaping on the straight distance pulls into the coast). Per mission: the median ``|phi|``
(bearing of the end off the heading) on steps within 0.6 of the end, and the share of
those steps with ``|phi| < 0.5`` (pointing at it). ``--ablate patch`` shows land in the
patch as 0 (water) to the policy, ``patch+map`` in the map too: a test of whether the
land the policy sees holds it off.

``--training JSON``: instead, ``episodes`` episodes (seeds 70000...) on ``field="random"``
with the ``AUVInformative-v0`` keywords ``JSON`` (e.g. ``{"dt": 0.2, "random_dock": 0.8}``),
the policy deterministic or, with ``--stochastic``, sampled as in training; prints the
reach rate and end reasons by the kind of end: a land-free field, water on a land field,
a dock.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from auv_gym.benchmark.informative_suite import load_informative_suite
from auv_gym.envs.informative_obs import STATE_NAMES
from baselines.training.geodesic import nearest_node, water_distance

#: Steps within this distance of the end enter the ``|phi|`` statistics.
NEAR = 0.6


def _ablate(obs: np.ndarray, how: str, k2: int) -> np.ndarray:
    out = obs.copy()
    n0 = len(STATE_NAMES)
    cut = {"none": n0, "patch": n0 + k2, "patch+map": out.shape[1]}[how]
    view = out[:, n0:cut]
    view[view < 0] = 0.0
    return out


def fly(model: object, cfg: object, mission: object, seeds: list[int], how: str) -> dict:
    """One batched rollout: per episode its path, reason; the near-end ``|phi|``s."""
    from auv_gym.envs.informative_vector import AUVInformativeVectorEnv

    n = len(seeds)
    env = AUVInformativeVectorEnv(n, config=cfg, field=mission.field, start=mission.start,
                                  end=mission.end)  # fmt: skip
    obs, _ = env.reset(seed=seeds)
    k2 = cfg.patch_size**2
    done = np.zeros(n, dtype=bool)
    paths: list[list[tuple[float, float]]] = [[] for _ in seeds]
    reasons = [""] * n
    phis: list[float] = []
    while not done.all():
        act, _ = model.predict(_ablate(obs, how, k2), deterministic=True)  # type: ignore[attr-defined]
        near = (obs[:, 0] < NEAR) & ~done
        phis += np.abs(obs[near, 1]).tolist()
        obs, _, term, trunc, info = env.step(act)
        for k in np.flatnonzero(~done):
            paths[k].append((float(info["x"][k]), float(info["y"][k])))
            if term[k] or trunc[k]:
                reasons[k], done[k] = str(info["reason"][k]), True
    return {"paths": [np.array(p) for p in paths], "reasons": reasons, "phis": np.array(phis)}


def report(name: str, mission: object, cfg: object, res: dict, seeds: list[int]) -> None:
    f, end, radius = mission.field, np.asarray(mission.end), cfg.harbour_radius
    geo = water_distance(f, end, [np.asarray(mission.start), end], radius)
    reasons, counts = np.unique(res["reasons"], return_counts=True)
    print(f"== {name}: end {end.tolist()} (on land: {bool(f.land_at(end[None])[0])}); "
          f"reasons {dict(zip(reasons.tolist(), counts.tolist(), strict=True))}")  # fmt: skip
    for s, p, why in zip(seeds, res["paths"], res["reasons"], strict=True):
        r = np.hypot(*(p - end).T)
        q = p[int(np.argmin(r))]
        seg = q + np.linspace(0.0, 1.0, 200)[:, None] * (end - q)
        harbour = np.hypot(*(seg - end).T) <= radius
        crosses = bool((f.land_at(seg) & ~harbour).any())
        g = float(geo[nearest_node(f, q)])
        print(f"  seed {s:5d} {why:14s} closest {r.min():.3f} at step {int(np.argmin(r))}/"
              f"{len(p)}, water distance there {g:.3f}, straight line crosses land {crosses}")  # fmt: skip
    ph = res["phis"]
    if ph.size:
        print(f"  |phi| within {NEAR} of the end: median {np.median(ph):.2f}, pointing at it "
              f"(|phi| < 0.5) {np.mean(ph < 0.5):.0%} of {ph.size} steps")  # fmt: skip


def _load(path: Path) -> object:
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    return PPO.load(str(path), device="cpu")


def training_reach(model: object, kwargs: dict, episodes: int, stochastic: bool) -> None:
    """Reach and end reasons by kind of end on the random bank (``--training``)."""
    from auv_gym.envs.informative_config import config_from_kwargs
    from auv_gym.envs.informative_vector import AUVInformativeVectorEnv

    env = AUVInformativeVectorEnv(episodes, config=config_from_kwargs(None, kwargs),
                                  field="random")  # fmt: skip
    obs, _ = env.reset(seed=list(range(70_000, 70_000 + episodes)))
    core = env.core
    kinds = []
    for i in range(episodes):
        f = core.fields.fields[int(core.field[i])]
        on_land = bool(f.land_at(core.end[i][None])[0])
        kinds.append("land-free" if not f.land.any() else "dock" if on_land else "water")
    done = np.zeros(episodes, dtype=bool)
    reasons = np.empty(episodes, dtype=object)
    while not done.all():
        act, _ = model.predict(obs, deterministic=not stochastic)  # type: ignore[attr-defined]
        obs, _, term, trunc, info = env.step(act)
        new = ~done & (term | trunc)
        reasons[new] = info["reason"][new]
        done |= new
    for kind in ("land-free", "water", "dock"):
        m = np.array(kinds) == kind
        if m.any():
            r, c = np.unique(reasons[m].astype(str), return_counts=True)
            print(f"{kind:9s} ends: {int(m.sum()):3d} episodes, reached {np.mean(reasons[m] == 'reached'):.0%}"
                  f" {dict(zip(r.tolist(), c.tolist(), strict=True))}")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--tier", default="informative")
    ap.add_argument("--ablate", choices=("none", "patch", "patch+map"), default="none")
    ap.add_argument("--training", default=None, help="JSON env keywords: the random bank")
    ap.add_argument("--stochastic", action="store_true", help="sample actions (--training)")
    args = ap.parse_args(argv)
    name = "probe_informative_docks"
    if not args.model.is_file():
        print(f"{name}: no model file {args.model}", file=sys.stderr)
        return 2
    if args.training is not None:
        try:
            kwargs = json.loads(args.training)
            if not isinstance(kwargs, dict) or not 1 <= args.episodes <= 4096:
                raise ValueError("--training must be a JSON object, --episodes in [1, 4096]")
            from auv_gym.envs.informative_config import config_from_kwargs

            config_from_kwargs(None, kwargs)
        except ValueError as exc:
            print(f"{name}: {exc}", file=sys.stderr)
            return 2
        training_reach(_load(args.model), kwargs, args.episodes, args.stochastic)
        return 0
    tiers, _ = load_informative_suite()
    if args.tier not in tiers:
        print(f"probe_informative_docks: --tier must be one of {sorted(tiers)}", file=sys.stderr)
        return 2
    t = tiers[args.tier]
    if not 1 <= args.episodes <= len(t.seeds):
        print(f"probe_informative_docks: --episodes must be in [1, {len(t.seeds)}]",
              file=sys.stderr)  # fmt: skip
        return 2
    model = _load(args.model)
    seeds = [int(s) for s in t.seeds[: args.episodes]]
    for m in t.missions:
        report(m.name, m, t.config, fly(model, t.config, m, seeds, args.ablate), seeds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
