"""The annealing chain's parts: random streams independent of how far a batch peeks, and
the incremental chain identical to the full re-evaluation reference in every mode."""

from __future__ import annotations

import numpy as np
import pytest

from auv_gym.fields import UncertaintyField
from auv_gym.planning import (
    AnnealingSchedule,
    default_endpoints,
    greedy_waypoints,
    plan_waypoints,
)
from auv_gym.planning.chain import RandomStream


def _stream(seed: int, block: int) -> RandomStream:
    rng = np.random.default_rng(seed)
    return RandomStream(lambda k: [rng.integers(0, 1000, size=k), rng.standard_normal(k)], block)


def test_a_stream_gives_the_same_numbers_however_far_ahead_it_is_asked_for() -> None:
    """One number at a time (the scalar chain) against peeks of up to 3.5 blocks at once
    (the batched chain): the same sequence, also when a peek exceeds the block size."""
    block, total = 64, 1000
    one = _stream(5, block)
    seq_one = []
    for _ in range(total):
        one.ensure(1)
        seq_one.append((one.lists[0][one.pos], one.lists[1][one.pos]))
        one.pos += 1
    peek = _stream(5, block)
    seq_peek: list[tuple[int, float]] = []
    rng = np.random.default_rng(0)
    while len(seq_peek) < total:
        ahead = int(rng.integers(1, int(3.5 * block)))
        peek.ensure(ahead)
        assert peek.size - peek.pos >= ahead
        used = int(rng.integers(1, ahead + 1))  # a batch consumes part of what it peeked at
        a, b = (x[peek.pos : peek.pos + used] for x in peek.arrays)
        seq_peek.extend(zip(a.tolist(), b.tolist(), strict=True))
        peek.pos += used
    assert seq_peek[:total] == seq_one


@pytest.fixture(scope="module")
def default_field() -> UncertaintyField:
    return UncertaintyField.default()


@pytest.mark.parametrize("method", ["paper", "adaptive"])
@pytest.mark.parametrize("allow_land", [True, False])
def test_the_incremental_chain_is_the_reference_chain_in_every_mode(
    default_field: UncertaintyField, method: str, allow_land: bool
) -> None:
    """Adaptive steps (with freezing) and land rejections, scalar and batched: move for move
    the chain of the full O(N^2) re-evaluation."""
    s, e = default_endpoints(default_field)
    if method == "paper":  # from the greedy path, cold: long rejection runs (batched)
        sched = AnnealingSchedule(t0=1e-2, cooling=0.6, t_min=1e-7, max_attempts=400)
        initial = greedy_waypoints(default_field, s, e, allow_land=allow_land)
    else:  # cooled fast to far below any gain: the chain freezes
        sched = AnnealingSchedule(t0=0.5, cooling=0.5, t_min=1e-12, max_attempts=300)
        initial = None
    kw = dict(schedule=sched, seed=11, method=method, chains=1, allow_land=allow_land)
    fast = plan_waypoints(default_field, s, e, initial=initial, **kw)
    ref = plan_waypoints(default_field, s, e, initial=initial, incremental=False, **kw)
    assert fast.info["attempts"] == ref.info["attempts"] > 2000
    np.testing.assert_array_equal(fast.waypoints, ref.waypoints)
    assert fast.history.attempts == ref.history.attempts
    assert fast.history.step_std == ref.history.step_std
    np.testing.assert_allclose(fast.history.energy, ref.history.energy, rtol=1e-12)
    if method == "paper":
        assert 0 < fast.info["batched_attempts"] < fast.info["attempts"]
        assert fast.info["proposals"] == ref.info["proposals"]
    else:
        assert len(set(fast.history.step_std)) > 3  # the steps were adapted
        assert len(fast.history) < sched.n_levels  # and the chain froze before t_min
        assert fast.info["chain_values"] == ref.info["chain_values"]
    if not allow_land:
        assert not default_field.land_at(fast.waypoints[1:-1]).any()
