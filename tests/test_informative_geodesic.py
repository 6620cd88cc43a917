"""Training-only dock options of ``AUVInformative-v0`` (issue 19): the water-path distance
(against a brute-force Dijkstra and a closed-form bound), the geodesic distance shaping
(it telescopes to the start's potential), and the dock share ``random_dock``."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import VecMonitor  # noqa: E402
from test_informative_learned import discounted_shaping  # noqa: E402

from auv_gym.envs.informative_config import InformativeConfig  # noqa: E402
from auv_gym.envs.informative_fields import draw_endpoints, make_bank  # noqa: E402
from auv_gym.fields import UncertaintyField  # noqa: E402
from baselines.sb3_vec import NativeVecEnv  # noqa: E402
from baselines.training.geodesic import water_distance  # noqa: E402
from baselines.training.hyperparams import _shaping  # noqa: E402
from baselines.training.shaping import DistanceShaping  # noqa: E402

STEP = 0.1
AXIS = np.round(np.arange(21) * STEP, 10)  # 0 .. 2, 21 nodes
START, END = np.array([0.5, 0.5]), np.array([1.5, 0.5])
#: The wall's top node (x = 1, y = 1.5): the wall is the nodes x = 1, y <= 1.5.
WALL_TOP = 1.5


def wall_field(pond: bool = False) -> UncertaintyField:
    """2 x 2 box, a wall x = 1 from the bottom to y = 1.5; ``pond``: a ring of land
    enclosing the node (0.3, 1.7)."""
    x, y = np.meshgrid(AXIS, AXIS)
    land = np.isclose(x, 1.0) & (y <= WALL_TOP + 1e-9)
    if pond:
        ring = np.maximum(np.abs(x - 0.3), np.abs(y - 1.7))
        land |= np.isclose(ring, STEP)
    return UncertaintyField(AXIS, AXIS, np.full(x.shape, 0.5), land)


def brute_force(field: UncertaintyField, end: np.ndarray, harbours: list, radius: float):
    """Plain heapq Dijkstra over the passable nodes (water, or within ``radius`` of a
    harbour), 8 neighbours, written independently of the code under test."""
    h, w = field.land.shape
    ok = [[not field.land[j, i] or any(math.hypot(field.lon[i] - p[0], field.lat[j] - p[1])
          <= radius for p in harbours) for i in range(w)] for j in range(h)]  # fmt: skip
    dist = [[math.inf] * w for _ in range(h)]
    dx, dy = field.lon[1] - field.lon[0], field.lat[1] - field.lat[0]
    j0 = int(round((end[1] - field.lat[0]) / dy))
    i0 = int(round((end[0] - field.lon[0]) / dx))
    dist[j0][i0] = 0.0
    queue = [(0.0, j0, i0)]
    while queue:
        d, j, i = heapq.heappop(queue)
        if d > dist[j][i]:
            continue
        for dj in (-1, 0, 1):
            for di in (-1, 0, 1):
                jj, ii = j + dj, i + di
                if (dj or di) and 0 <= jj < h and 0 <= ii < w and ok[jj][ii]:
                    nd = d + math.hypot(dj * dy, di * dx)
                    if nd < dist[jj][ii]:
                        dist[jj][ii] = nd
                        heapq.heappush(queue, (nd, jj, ii))
    return np.array(dist)


def test_water_distance_equals_brute_force_and_goes_round_the_wall() -> None:
    f = wall_field(pond=True)
    got = water_distance(f, END, [START, END], 0.2)
    want = brute_force(f, END, [START, END], 0.2)
    assert np.array_equal(np.isinf(got), np.isinf(want))
    assert np.isinf(got[17, 3])  # the node inside the pond has no water path
    fin = np.isfinite(want)
    assert np.allclose(got[fin], want[fin], rtol=1e-12, atol=1e-12)
    # Closed-form bounds at the start: a grid path crosses x = 1 at a node above the wall
    # (y >= 1.6), so it is >= 2 hypot(0.5, 1.1) = 2.42; the 8-neighbour metric is within
    # 8.24 % of the straight lengths of that polyline. The straight distance is 1.0 (a
    # distance that ignores the land gives it).
    lo = 2 * math.hypot(0.5, WALL_TOP + STEP - 0.5)
    assert lo <= got[5, 5] <= 1.0824 * lo


def test_a_dock_end_is_reached_through_its_harbour_only() -> None:
    f = wall_field()
    dock = np.array([1.0, 0.7])  # a wall node with water either side
    d = water_distance(f, dock, [START, dock], 0.2)
    assert d[5, 5] == pytest.approx(brute_force(f, dock, [START, dock], 0.2)[5, 5])
    assert 0.5 <= d[5, 5] < 0.6  # (0.5, 0.5) -> the harbour's water -> the dock node
    with pytest.raises(ValueError, match="on land outside every harbour"):
        water_distance(f, dock, [START], 0.05)


def _shaping_sums(gamma: float, weight: float, n: int, **kw: object) -> tuple[np.ndarray, ...]:
    """Random actions until every sub-env finished one episode: per sub-env the discounted
    sum of (shaped - raw) reward over its first episode, and the start, end and field."""
    raw = VecMonitor(NativeVecEnv.make(n, "AUVInformative-v0", dt=0.5, **kw))  # type: ignore[arg-type]
    raw.seed(3)
    env = DistanceShaping(raw, distance_weight=weight, gamma=gamma, distance="geodesic")
    env.reset()
    core = env.geodesic.core  # type: ignore[union-attr]
    first = (core.start.copy(), core.end.copy(), core.field.copy())
    acc = discounted_shaping(raw, env, n, gamma)
    return (acc, *first)


@pytest.mark.parametrize("gamma", [1.0, 0.95])
def test_geodesic_shaping_telescopes_to_the_water_distance_of_the_start(gamma: float) -> None:
    # sum_t gamma^t F_t = gamma^T Phi(terminal) - Phi(s_0) = w d_water(start): the round-
    # the-wall distance (~2.5), not the straight 1.0 (a shaping on obs[0] gives that), and
    # not w (d_0 - gamma^T d_T) (the terminal potential left in: off by >= 0.2 here).
    f = wall_field()
    sums, *_ = _shaping_sums(gamma, 2.0, 3, field=f, start=START, end=END, time_budget=6.0)
    want = 2.0 * brute_force(f, END, [START, END], 0.2)[5, 5]
    assert np.allclose(sums, want, rtol=1e-5, atol=1e-5)


def test_geodesic_shaping_on_the_random_bank_telescopes_per_field() -> None:
    # land fields: the brute-force water distance of the start; land-free fields: r_0.
    sums, start, end, field = _shaping_sums(1.0, 1.0, 4, field="random", time_budget=8.0)
    bank = make_bank("random", InformativeConfig())
    kinds = set()
    for k in range(4):
        f = bank.fields[int(field[k])]
        if f.land.any():
            d = brute_force(f, end[k], [start[k], end[k]], 0.2)
            j, i = (int(round((start[k][a] - ax[0]) / (ax[1] - ax[0])))
                    for a, ax in ((1, f.lat), (0, f.lon)))  # fmt: skip
            want = d[j, i]
        else:
            want = float(np.hypot(*(start[k] - end[k])))
        kinds.add(bool(f.land.any()))
        assert sums[k] == pytest.approx(want, rel=1e-5, abs=1e-5)
    assert kinds == {True, False}  # both kinds of field were checked


@pytest.mark.parametrize("share", [0.0, 1.0])
def test_random_dock_sets_the_share_of_dock_endpoints(share: float) -> None:
    cfg = InformativeConfig(random_land=1.0, random_dock=share)
    bank = make_bank("random", cfg)
    rng = np.random.default_rng(5)
    on_land = []
    for _ in range(40):
        i, s, e = draw_endpoints(rng, bank, cfg)
        if bank.water(i).docks.size:
            on_land += [bool(bank.fields[i].land_at(p[None])[0]) for p in (s, e)]
    assert len(on_land) >= 40
    assert all(on_land) if share == 1.0 else not any(on_land)


def test_random_dock_default_is_the_old_share_and_bad_values_are_refused() -> None:
    assert InformativeConfig().random_dock == 0.5
    for bad in (-0.1, 1.5):
        with pytest.raises(ValueError, match="random_dock"):
            InformativeConfig(random_dock=bad)
    with pytest.raises(ValueError, match="shaping.distance"):
        _shaping({"shaping": {"distance_weight": 1.0, "distance": "manhattan"}}, "x", "p")
    raw = VecMonitor(NativeVecEnv.make(1, "AUVInformative-v0"))
    with pytest.raises(ValueError, match="distance must be one of"):
        DistanceShaping(raw, distance_weight=1.0, gamma=1.0, distance="manhattan")
