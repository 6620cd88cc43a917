"""A SHA-256 digest of long seeded ``AUVInformative-v0`` rollouts (vector and single env):
every observation, reward, termination and info array, byte for byte.

    python scripts/hash_informative.py [--num-envs 256] [--steps 3000]

Run it on two commits (e.g. from a ``git worktree`` at the older one) to show that a change
of the step or observation code leaves the env's outputs bit-identical.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
from typing import Any

import numpy as np

from auv_gym.envs.informative import AUVInformativeEnv
from auv_gym.envs.informative_vector import AUVInformativeVectorEnv

#: The rollouts: keyword arguments of both envs (default field, random fields and
#: endpoints, the Dict observation, an energy weight, a short budget).
CASES: tuple[dict[str, Any], ...] = (
    {},
    {"field": "random", "obs_type": "dict"},
    {"field": "random", "time_budget": 20.0, "energy_weight": 0.3},
    {"field": "random", "start": (2.5, 3.0), "end": (3.5, 3.4), "time_budget": 30.0},
)


def _feed(h: Any, value: Any) -> None:
    if isinstance(value, dict):
        for key in sorted(value):
            h.update(key.encode())
            _feed(h, value[key])
    elif isinstance(value, np.ndarray) and value.dtype != object:
        h.update(str((value.dtype.str, value.shape)).encode())
        h.update(np.ascontiguousarray(value).tobytes())
    else:
        h.update(repr(np.asarray(value, dtype=object).tolist()).encode())


def vector_digest(kwargs: dict[str, Any], n: int, steps: int, copy: bool) -> str:
    """Digest of ``steps`` vector steps (random actions; a masked reset with headings
    every 500 steps), with every output hashed."""
    env = AUVInformativeVectorEnv(n, copy=copy, **kwargs)
    h = hashlib.sha256()
    _feed(h, env.reset(seed=7))
    rng = np.random.default_rng(3)
    for t in range(steps):
        a = rng.uniform(-1.2, 1.2, (n, 1)).astype(np.float32)
        _feed(h, env.step(a))
        if t % 500 == 499:
            mask = rng.random(n) < 0.3
            heads = rng.uniform(-4, 4, n).tolist()
            _feed(h, env.reset(options={"reset_mask": mask, "heading": heads}))
    return h.hexdigest()


def single_digest(kwargs: dict[str, Any], episodes: int) -> str:
    """Digest of ``episodes`` single-env episodes (random actions)."""
    env = AUVInformativeEnv(**kwargs)
    h = hashlib.sha256()
    rng = np.random.default_rng(5)
    for e in range(episodes):
        _feed(h, env.reset(seed=100 + e))
        done = False
        while not done:
            obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
            _feed(h, (obs, np.float64(r), term, trunc, info))
            done = term or trunc
    return h.hexdigest()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--num-envs", type=int, default=256)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--episodes", type=int, default=3)
    args = ap.parse_args(argv)
    if args.num_envs < 1 or args.steps < 1 or args.episodes < 1:
        print("hash_informative: --num-envs, --steps and --episodes must be >= 1", file=sys.stderr)
        return 2
    for k, kwargs in enumerate(CASES):
        for copy in (True, False):
            d = vector_digest(kwargs, args.num_envs, args.steps, copy)
            print(f"vector case {k} copy={copy}: {d}")
        print(f"single case {k}: {single_digest(kwargs, args.episodes)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
