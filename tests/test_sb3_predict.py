""":class:`baselines.sb3_predict.FastPredictor` gives SB3's own ``predict`` actions, bit for
bit, for the shipped PPO models (clipped Gaussian means / samples) and an off-policy one
(squashed, then unscaled), on observations wide enough to reach the action bounds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from baselines.sb3_predict import FastPredictor

MODELS = Path(__file__).resolve().parents[1] / "baselines" / "models"


def _load(name: str) -> object:
    import stable_baselines3 as sb3

    cls = {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}[Path(name).name.split("_")[0]]
    return cls.load(str(MODELS / f"{name}.zip"), device="cpu")


@pytest.mark.parametrize("name", ["ppo_paper", "ppo_patch", "best/sac_paper"])
def test_fast_predict_is_sb3_predict_bit_for_bit(name: str) -> None:
    import torch

    model = _load(name)
    fast = FastPredictor(model)
    shape = model.observation_space.shape  # type: ignore[attr-defined]
    rng = np.random.default_rng(0)
    obs = (rng.standard_normal((257, *shape)) * 4.0).astype(np.float32)
    want = model.predict(obs, deterministic=True)[0]  # type: ignore[attr-defined]
    got = fast.predict(obs, deterministic=True)[0]
    assert got.dtype == want.dtype and np.array_equal(got, want)
    torch.manual_seed(3)
    want = model.predict(obs, deterministic=False)[0]  # type: ignore[attr-defined]
    torch.manual_seed(3)
    got = fast.predict(obs, deterministic=False)[0]
    assert np.array_equal(got, want)
    # The bounds matter here: the raw policy output leaves [-1, 1] for some observations.
    with torch.no_grad():
        raw = model.policy._predict(torch.as_tensor(obs), deterministic=False).numpy()  # type: ignore[attr-defined]
    if not model.policy.squash_output:  # type: ignore[attr-defined]
        assert (np.abs(raw) > 1).any()


def test_a_wrong_observation_shape_is_refused() -> None:
    fast = FastPredictor(_load("ppo_paper"))
    with pytest.raises(ValueError, match=r"shape \(n, 2\)"):
        fast.predict(np.zeros((4, 11), np.float32))
    with pytest.raises(ValueError, match=r"shape \(n, 2\)"):
        fast.predict(np.zeros(2, np.float32))
