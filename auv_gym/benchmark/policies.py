"""How the benchmark queries a policy and reports numbers, shared by the waypoint tiers'
scoring (:mod:`~auv_gym.benchmark.scoring`) and the informative tiers'
(:mod:`~auv_gym.benchmark.informative_scoring`): the policy adapter and its checks, the
JSON conversion of results, the progress callback."""

from __future__ import annotations

import contextlib
import math
import sys
from collections.abc import Callable, Iterator
from dataclasses import asdict
from typing import Any

import numpy as np

from auv_gym.validation import check_int

#: Torch's threads while the benchmark queries a policy (``evaluate(..., torch_threads=)``):
#: a small MLP's forward pass on a batch of a few hundred observations is no faster on more,
#: and on a loaded machine extra threads only contend (the shipped ``ppo_paper`` on ``calm``,
#: 4 episodes, 2 cores at load 8: 84 s on torch's default 2 threads, 8.5 s on 1).
TORCH_THREADS = 1


def fmt_float(x: float) -> str:
    return f"{x:.3f}" if math.isfinite(x) else ("inf" if x > 0 else "-inf")


def jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


class TierResult:
    """What a frozen result dataclass of one tier shares (the waypoint tiers'
    ``BenchmarkResult``, the informative tiers' ``InformativeResult``): its JSON form and
    its one-line summary ``"<tier>: score S [lo, hi], <parts>"``, the parts its own
    :meth:`_summary_parts`."""

    tier: str
    score: float
    ci: tuple[float, float]

    def to_dict(self) -> dict[str, Any]:
        """The fields as JSON-able values (tuples as lists, an infinite bound as ``None``)."""
        return jsonable(asdict(self))  # type: ignore[call-overload]

    def summary_line(self) -> str:
        """``"<tier>: score S [lo, hi], "`` then the record's parts, comma separated."""
        lo, hi = self.ci
        head = f"{self.tier}: score {self.score:.3f} [{fmt_float(lo)}, {fmt_float(hi)}]"
        return ", ".join((head, *self._summary_parts()))

    def _summary_parts(self) -> tuple[str, ...]:
        raise NotImplementedError


def check_torch_threads(n: int | None) -> int | None:
    """``n`` (``None``: leave torch's setting) or a ``ValueError`` naming ``torch_threads``."""
    return None if n is None else check_int("torch_threads", n, 1, 4096)


@contextlib.contextmanager
def limit_torch_threads(n: int | None) -> Iterator[None]:
    """Torch on ``n`` threads inside the block, its own setting restored after; nothing
    when ``n`` is ``None`` or torch was never imported (then the policy is no torch model,
    and the benchmark never imports torch itself)."""
    torch = sys.modules.get("torch")
    if n is None or torch is None:
        yield
        return
    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)


class PolicyPredictor:
    """A policy as the rollout's predictor: ``predict(obs) -> ((n, 1) float32, None)``.

    A plain callable gets the ``(n, d)`` observation batch; an object with ``predict``
    is called SB3's way, ``predict(obs, state, episode_start, deterministic)``, with its
    recurrent state carried and ``episode_start`` true on the first step only.
    """

    def __init__(self, policy: Any, deterministic: bool) -> None:
        self.policy = policy
        self.deterministic = deterministic
        self.sb3 = callable(getattr(policy, "predict", None))
        self.state: Any = None
        self.started = False

    def predict(self, observation: Any, *_: Any, **__: Any) -> tuple[np.ndarray, None]:
        # a Dict observation (the informative tiers' CNN layout) is a dict of batches
        first = next(iter(observation.values())) if isinstance(observation, dict) else observation
        n = first.shape[0]
        if self.sb3:
            starts = np.full(n, not self.started)
            out, self.state = self.policy.predict(
                observation, self.state, starts, self.deterministic
            )
        else:
            out = self.policy(observation)
            if isinstance(out, tuple) and len(out) == 2 and isinstance(out[0], np.ndarray):
                out = out[0]  # an SB3-style (action, state) from a bound predict
        self.started = True
        a = np.asarray(out, dtype=np.float32)
        if a.shape not in ((n,), (n, 1)):
            raise ValueError(
                f"policy returned actions of shape {a.shape} for a batch of {n} observations; "
                f"expected ({n},) or ({n}, 1)"
            )
        return a.reshape(n, 1), None


def check_policy(policy: Any, seed: int | None) -> bool:
    """Whether the policy acts deterministically; seeds it (SB3's ``set_random_seed``)."""
    if not callable(policy) and not callable(getattr(policy, "predict", None)):
        raise TypeError(
            "policy must be a callable on a batch of observations (n, d) -> (n,) or (n, 1) "
            "actions, or an object with SB3's predict(obs, state, episode_start, "
            f"deterministic); got {type(policy).__name__}"
        )
    if seed is None:
        return True
    seed = check_int("seed", seed, 0, 2**32 - 1)
    set_seed = getattr(policy, "set_random_seed", None)
    if not callable(set_seed):
        raise ValueError(
            "seed must be None for a policy without set_random_seed (a plain callable: seed "
            "its own numpy Generator); an int seeds a stochastic SB3 model and samples its "
            "actions (deterministic=False)"
        )
    set_seed(seed)
    return False


def progress_printer(progress: Any) -> Callable[[str], None]:
    if callable(progress):
        return progress
    if progress:
        return lambda m: print(m, file=sys.stderr, flush=True)
    return lambda _m: None
