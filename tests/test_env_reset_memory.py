"""A vector reset that fails for want of memory changes nothing: its buffers are
allocated before the first state change (checked against a twin env that never saw the
failed reset), and the waypoint buffer's size is checked before it is allocated."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from auv_gym.envs.vector import AUVWaypointVectorEnv

N = 3
KW: dict[str, Any] = {"current_model": "gradient", "current_grid_size": 64, "current_bank_size": 2}
LONG = [[0.1 * k, 0.05 * k * (-1) ** k] for k in range(11)]  # 11 waypoints > 5 drawn


def _same_steps(a: AUVWaypointVectorEnv, b: AUVWaypointVectorEnv, k: int) -> None:
    act = np.full((N, 1), -0.4, dtype=np.float32)
    for _ in range(k):
        ra, rb = a.step(act), b.step(act)
        for x, y in zip(ra[:4], rb[:4], strict=True):
            np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize(
    ("options", "fail_width"),
    [
        ({"mission": LONG}, 11),  # the waypoint buffer grows to 11 points
        ({"missions": [LONG[:3], LONG, LONG[:7]]}, 11),
        ({"config": {"noise_chunk": 13, "dt": 0.05}}, 13),  # a new noise buffer
    ],
)
def test_a_vector_reset_out_of_memory_leaves_the_env_as_its_twin(
    monkeypatch: pytest.MonkeyPatch, options: dict[str, Any], fail_width: int
) -> None:
    """The old code grew the waypoint buffer inside the per-env loop (after reseeding and
    resetting env 0) and set the new config before allocating its noise buffer."""
    a, b = AUVWaypointVectorEnv(N, **KW), AUVWaypointVectorEnv(N, **KW)
    for e in (a, b):
        e.reset(seed=5)
    _same_steps(a, b, 3)
    zeros = np.zeros

    def failing_zeros(shape: Any, *args: Any, **kw: Any) -> Any:
        if isinstance(shape, tuple) and len(shape) >= 3 and shape[:2] == (N, fail_width):
            raise MemoryError("injected")
        return zeros(shape, *args, **kw)

    with monkeypatch.context() as m:
        m.setattr(np, "zeros", failing_zeros)
        with pytest.raises(MemoryError, match="injected"):
            a.reset(seed=9, options=options)
    assert a.config == b.config and a.episode_config == b.episode_config
    _same_steps(a, b, 5)
    for x, y in zip(a.reset(), b.reset(), strict=True):  # the generators were not reseeded
        if isinstance(x, np.ndarray):
            np.testing.assert_array_equal(x, y)
    _same_steps(a, b, 3)
    # and the reset itself works once memory is there
    obs, _ = a.reset(seed=9, options=options)
    assert np.isfinite(obs).all()
    assert np.isfinite(a.step(np.zeros((N, 1), dtype=np.float32))[0]).all()


def test_a_waypoint_buffer_over_the_cap_is_refused_before_allocating() -> None:
    """4096 envs x 40000 waypoints x 16 bytes = 2.4 GiB > 2 GiB (the old code tried)."""
    env = AUVWaypointVectorEnv(4096, noise_chunk=1)
    with pytest.raises(ValueError, match="num_envs, mission"):
        env.reset(seed=0, options={"mission": [[0.001 * k, 0.0] for k in range(40_000)]})
