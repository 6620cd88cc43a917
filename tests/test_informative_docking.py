"""The pursuit docking law around a learned policy (baselines/informative/docking.py)."""

from __future__ import annotations

import numpy as np
import pytest

from auv_gym.envs.informative_vector import AUVInformativeVectorEnv
from auv_gym.fields import UncertaintyField
from baselines.informative.docking import DockingPolicy

AXIS = np.round(np.arange(21) * 0.1, 10)


class Circler:
    """A stand-in for an SB3 model: always the same turn (it orbits, never homes)."""

    def __init__(self, u: float) -> None:
        self.u = u

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
        return np.full((len(obs), 1), self.u, dtype=np.float32), None


def test_the_law_replaces_the_action_only_within_the_radius() -> None:
    obs = np.zeros((4, 12), dtype=np.float32)
    obs[:, 0] = [0.1, 0.49, 0.51, 2.0]  # r
    obs[:, 1] = [0.2, -1.0, 0.3, 0.3]  # phi
    u = DockingPolicy(Circler(0.7), radius=0.5, gain=3.0)(obs)
    assert u.shape == (4, 1)
    assert np.allclose(u[:, 0], [0.6, -1.0, 0.7, 0.7])


def test_bad_settings_are_refused() -> None:
    with pytest.raises(ValueError, match="radius"):
        DockingPolicy(Circler(0.0), radius=0.0)
    with pytest.raises(ValueError, match="gain"):
        DockingPolicy(Circler(0.0), gain=-1.0)
    with pytest.raises(TypeError, match="SB3 model"):
        DockingPolicy(lambda o: o)


def _fly(policy: DockingPolicy | None, n: int = 4) -> list[str]:
    # a coast x <= 1 with a dock at (1, 1); the vehicles start 0.4 off it in water
    x, y = np.meshgrid(AXIS, AXIS)
    field = UncertaintyField(AXIS, AXIS, np.full(x.shape, 0.5), x <= 1.0 + 1e-9)
    env = AUVInformativeVectorEnv(n, field=field, start=np.array([1.4, 1.0]),
                                  end=np.array([1.0, 1.0]), time_budget=20.0)  # fmt: skip
    obs, _ = env.reset(seed=list(range(n)))
    circler = Circler(1.0)
    done = np.zeros(n, dtype=bool)
    reasons = [""] * n
    while not done.all():
        act = circler.predict(obs)[0] if policy is None else policy(obs)
        obs, _, term, trunc, info = env.step(act)
        for k in np.flatnonzero(~done & (term | trunc)):
            reasons[k], done[k] = str(info["reason"][k]), True
    return reasons


def test_the_law_enters_a_coastal_dock_the_orbiting_policy_never_reaches() -> None:
    assert "reached" not in _fly(None)  # the circler alone orbits until the budget
    assert _fly(DockingPolicy(Circler(1.0), radius=0.5)) == ["reached"] * 4
