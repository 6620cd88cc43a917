"""World-frame HJB arguments: NumPy scalars are accepted as the numbers they hold (the
same solve as with Python numbers), and a grid too large is refused from its node count
before any axis is built."""

from __future__ import annotations

import math
import tracemalloc
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from auv_gym.hjb import HJBConfig
from auv_gym.hjb.world.chain import MAX_NODES, check_handover, check_resolution, leg_grid
from auv_gym.hjb.world.solver import solve_leg

CFG = HJBConfig(n_r=20, n_phi=16)


@pytest.mark.parametrize("h", [2e-7, 3e-9, 1e-10, 1e-300, 5e-324])
def test_a_huge_grid_is_refused_without_allocating_it(h: float) -> None:
    """At h = 2e-7 the old code built two 80 MB axes before counting (1e-10: MemoryError)."""
    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match="nodes.*increase h"):
            leg_grid(CFG, [0.0, 0.0], [1.0, 0.0], None, 0.5, h, 64)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 2**20


def test_the_node_count_is_exact_at_the_limit() -> None:
    """Box [-0.5, 1.5] x [-0.5, 0.5] with the target (1, 0) on a node: (2 / h + 1) (1 / h
    + 1) nodes per heading; the largest accepted grid is at most MAX_NODES."""
    h, n_theta = 0.002, 98
    nx, ny = round(2 / h) + 1, round(1 / h) + 1
    grid = leg_grid(CFG, [0.0, 0.0], [1.0, 0.0], None, 0.5, h, n_theta)
    assert (grid.xs.size, grid.ys.size) == (nx, ny) and nx * ny * n_theta <= MAX_NODES
    with pytest.raises(ValueError, match=f"{nx * ny * 100} nodes"):
        leg_grid(CFG, [0.0, 0.0], [1.0, 0.0], None, 0.5, h, 100)


def test_numpy_scalars_are_accepted_as_their_values() -> None:
    """The old code refused n_theta=np.int64(16) and h=np.float32(0.05)."""
    got = check_resolution(CFG, np.float32(0.5), np.float32(0.05), np.int64(16), np.float32(0.15))
    assert got == (0.5, float(np.float32(0.05)), 16, float(np.float32(0.15)))
    assert all(type(v) in (float, int) for v in got)
    assert check_handover(CFG, np.array(0.125)) == 0.125
    for bad, name in (
        (np.float32(0.0), "h"),
        (np.int64(7), "n_theta"),
        (np.float64(math.nan), "h"),
    ):
        with pytest.raises(ValueError, match=name):
            check_resolution(
                CFG, 0.5, bad if name == "h" else 0.05, bad if name == "n_theta" else 16
            )
    with pytest.raises(ValueError, match="n_theta"):
        check_resolution(CFG, 0.5, 0.05, np.float64(16.0))
    kw = dict(margin=0.4, handover=0.1, coarse_to_fine=False)
    a = solve_leg(CFG, [0.0, 0.0], [0.5, 0.2], h=np.float32(0.05), n_theta=np.int64(16),
                  tol=np.float32(1e-4), max_sweeps=np.int32(5000), **kw)  # fmt: skip
    b = solve_leg(CFG, [0.0, 0.0], [0.5, 0.2], h=float(np.float32(0.05)), n_theta=16,
                  tol=float(np.float32(1e-4)), max_sweeps=5000, **kw)  # fmt: skip
    assert type(a.h) is float and type(a.n_theta) is int
    np.testing.assert_array_equal(a.value, b.value)


def test_the_leg_cache_checks_the_resolution_before_hashing_the_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The old code hashed int(n_theta): n_theta = 8.5 (or np.float64(8.0)) found and
    returned the cached n_theta = 8 leg instead of refusing."""
    from auv_gym.hjb.world.cache import load_or_solve_leg

    monkeypatch.setenv("AUV_GYM_CACHE", str(tmp_path))
    kw: dict[str, Any] = {"margin": 0.3, "h": 0.05, "handover": 0.1, "tol": 1e-3}
    first = load_or_solve_leg(CFG, [0.0, 0.0], [0.3, 0.1], n_theta=8, **kw)
    again = load_or_solve_leg(CFG, [0.0, 0.0], [0.3, 0.1], n_theta=np.int64(8), **kw)
    np.testing.assert_array_equal(again.value, first.value)
    for bad in (8.5, np.float64(8.0), np.int64(9)):
        with pytest.raises(ValueError, match="n_theta"):
            load_or_solve_leg(CFG, [0.0, 0.0], [0.3, 0.1], n_theta=bad, **kw)
    with pytest.raises(ValueError, match="h"):
        load_or_solve_leg(CFG, [0.0, 0.0], [0.3, 0.1], n_theta=8, **dict(kw, h=np.float32(-1)))
