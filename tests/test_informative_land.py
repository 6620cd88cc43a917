"""Land in the random fields of AUVInformative-v0 (docs/MODEL.md §6): the coast where the
recipe puts it, the fraction of fields with land, endpoints joined through water (checked
by a brute-force flood fill on the field's own grid), determinism, single = vector and
the failure rule on land."""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import pytest

from auv_gym.envs.informative import AUVInformativeEnv
from auv_gym.envs.informative_config import InformativeConfig
from auv_gym.envs.informative_fields import (
    RANDOM_ENDPOINT_MARGIN,
    draw_endpoints,
    make_bank,
    random_field,
)
from auv_gym.envs.informative_vector import AUVInformativeVectorEnv
from auv_gym.envs.informative_water import WaterMap, draw_connected
from auv_gym.fields import UncertaintyField, add_random_land, random_land_mask

CFG = InformativeConfig()


@pytest.fixture(scope="module")
def bank():
    return make_bank("random", CFG)


def land_indices(bank):
    return [i for i, f in enumerate(bank.fields) if f.land.any()]


def flood_connected(field, s, e, radius):
    """Brute force: breadth-first search over the grid's nodes, 4-neighbours, through
    water nodes and any node within ``radius`` of ``s`` or ``e`` (the harbour rule), from
    the nodes ``s`` can step to (its nearest node and its harbour's nodes) to ``e``'s."""
    lon, lat, land = field.lon, field.lat, field.land
    ny, nx = land.shape

    def near(p):
        out = set()
        for j in range(ny):
            for i in range(nx):
                if math.hypot(lon[i] - p[0], lat[j] - p[1]) <= radius:
                    out.add((j, i))
        i = int(np.argmin(np.abs(lon - p[0])))
        j = int(np.argmin(np.abs(lat - p[1])))
        if not land[j, i]:
            out.add((j, i))
        return out

    ns, ne = near(s), near(e)
    passable = ~land
    for j, i in ns | ne:
        passable[j, i] = True
    seen, todo = set(ns), deque(ns)
    while todo:
        j, i = todo.popleft()
        if (j, i) in ne:
            return True
        for dj, di in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            q = (j + dj, i + di)
            if 0 <= q[0] < ny and 0 <= q[1] < nx and passable[q] and q not in seen:
                seen.add(q)
                todo.append(q)
    return False


def test_the_coast_enters_from_one_side_as_a_prefix_of_every_line():
    """Without islands the land is, on every grid line across the chosen side, a prefix
    starting at that side, no deeper than the recipe's depth + wiggle allows."""
    lon = np.round(np.arange(0.0, 5.0 + 1e-9, 0.05), 9)
    lat = np.round(np.arange(0.0, 6.0 + 1e-9, 0.05), 9)
    sides = set()
    for seed in range(40):
        land = random_land_mask(np.random.default_rng(seed), lon, lat, islands=0)
        views = {"west": land, "east": land[:, ::-1], "south": land.T, "north": land.T[:, ::-1]}
        side = max(views, key=lambda k: views[k][:, 0].sum())  # the edge most on land
        v = views[side]
        sides.add(side)
        depth = v.sum(axis=1)
        for row, d in zip(v, depth, strict=True):
            assert row[:d].all() and not row[d:].any()
        step = 0.05
        deepest = 1.5 + 0.8 * (1 + 1 / 2 + 1 / 3)
        assert depth.max() * step <= deepest + step
        assert v.any(axis=1).mean() > 0.5  # a coast, not a speck
    assert sides == {"west", "east", "south", "north"}


def test_islands_are_small_and_land_is_zero_information():
    f = random_field(np.random.SeedSequence(7), 1.0)
    assert f.land.any() and np.all(f.values[f.land] == 0.0)
    peaks = random_field(np.random.SeedSequence(7), 0.0)
    assert not peaks.land.any()
    assert np.array_equal(f.values[~f.land], peaks.values[~f.land])
    centres = np.array(peaks.metadata["centers"])
    assert not f.land_at(centres).any()
    # the recipe's islands: without them every land node touches the coast's side
    lon, lat = peaks.lon, peaks.lat
    with_islands = [random_land_mask(np.random.default_rng(s), lon, lat) for s in range(30)]
    from scipy import ndimage

    small = 0
    for land in with_islands:
        lab, n = ndimage.label(land)
        edge = set(np.unique(np.concatenate([lab[0], lab[-1], lab[:, 0], lab[:, -1]]))) - {0}
        for k in range(1, n + 1):
            if k not in edge:
                small += 1
                j, i = np.nonzero(lab == k)
                assert np.ptp(lon[i]) <= 0.6 + 1e-9 and np.ptp(lat[j]) <= 0.6 + 1e-9
    assert small > 0


def test_fraction_of_fields_with_land():
    lon = np.linspace(0.0, 5.0, 21)
    lat = np.linspace(0.0, 6.0, 25)
    f = UncertaintyField(lon, lat, np.ones((25, 21)), name="flat")
    n = 400
    for p in (0.0, 0.5, 1.0):
        got = sum(
            add_random_land(f, np.random.default_rng(s), probability=p).land.any() for s in range(n)
        )
        assert abs(got / n - p) <= 4 * math.sqrt(p * (1 - p) / n) + 1e-12
    bank = make_bank("random", CFG)
    k = len(land_indices(bank))
    assert 16 <= k <= 48  # Binomial(64, 0.5): 4 standard deviations
    assert not land_indices(make_bank("random", CFG.replace(random_land=0.0)))


def test_random_endpoints_are_joined_through_water(bank):
    """Every drawn pair on a field with land: water or a dock (a coastal land node), in
    the margin, the distance range, and joined through water (brute-force flood fill)."""
    rng = np.random.default_rng(3)
    r = CFG.harbour_radius
    x0, x1, y0, y1 = bank.bounds
    m = RANDOM_ENDPOINT_MARGIN
    docks = 0
    for i in land_indices(bank)[:12]:
        f = bank.fields[i]
        for _ in range(2):
            index, s, e = draw_endpoints(rng, bank, CFG, index=i)
            assert index == i
            for p in (s, e):
                assert x0 + m <= p[0] <= x1 - m and y0 + m <= p[1] <= y1 - m
                docks += bool(f.land_at(p))
            d = math.dist(s, e)
            assert CFG.random_min_distance - 1e-9 <= d <= CFG.random_max_distance + 1e-9
            assert flood_connected(f, s, e, r)
    assert docks > 0  # some endpoints are docks on land


def test_a_wall_is_never_crossed():
    """Power: a field cut in two by a wall of land. Unconnected draws would put about
    half the pairs across it; the brute force agrees the halves are not joined."""
    lon = np.round(np.arange(0.0, 5.0 + 1e-9, 0.025), 9)
    lat = np.round(np.arange(0.0, 6.0 + 1e-9, 0.025), 9)
    x, _ = np.meshgrid(lon, lat)
    land = (x >= 2.3) & (x <= 2.7)
    f = UncertaintyField(lon, lat, np.where(land, 0.0, 0.5), land)
    water = WaterMap(f, CFG.harbour_radius)
    box = (np.array([0.3, 0.3]), np.array([4.7, 5.7]))
    rng = np.random.default_rng(0)
    for _ in range(60):
        s, e = draw_connected(rng, water, box, (1.0, 3.0))
        assert (s[0] < 2.5) == (e[0] < 2.5)
    west, east = np.array([1.0, 3.0]), np.array([4.0, 3.0])
    assert not water.connected(west, east) and not flood_connected(f, west, east, 0.2)
    assert water.connected(west, np.array([1.5, 4.5]))


def test_determinism(bank):
    a = random_field(np.random.SeedSequence(123), 1.0)
    b = random_field(np.random.SeedSequence(123), 1.0)
    c = random_field(np.random.SeedSequence(124), 1.0)
    assert np.array_equal(a.land, b.land) and np.array_equal(a.values, b.values)
    assert not np.array_equal(a.land, c.land)
    i = land_indices(bank)[0]
    draws = [draw_endpoints(np.random.default_rng(9), bank, CFG, index=i) for _ in range(2)]
    assert np.array_equal(draws[0][1], draws[1][1]) and np.array_equal(draws[0][2], draws[1][2])


def test_single_equals_vector_on_land_fields_and_field_is_the_episodes():
    n, seed = 6, 21
    vec = AUVInformativeVectorEnv(n, field="random", time_budget=4.0)
    singles = [AUVInformativeEnv(field="random", time_budget=4.0) for _ in range(n)]
    vo, _ = vec.reset(seed=seed)
    so = [s.reset(seed=seed + i)[0] for i, s in enumerate(singles)]
    assert any(s.field.land.any() for s in singles)
    for i, s in enumerate(singles):
        assert s.field is s.core.fields.fields[int(vec.core.field[i])]
        assert np.array_equal(s.start, vec.core.start[i]) and np.array_equal(s.end, vec.core.end[i])
    rng = np.random.default_rng(0)
    alive = np.ones(n, dtype=bool)  # compared up to each sub-env's first end (autoreset)
    for _ in range(150):
        a = rng.uniform(-1, 1, (n, 1)).astype(np.float32)
        for i in np.flatnonzero(alive):
            assert np.array_equal(vo[i], so[i])
        vo, vr, vt, _, _ = vec.step(a)
        for i in np.flatnonzero(alive):
            so[i], r, t, _, _ = singles[i].step(a[i])
            assert r == vr[i] and t == vt[i]
        alive &= ~vt
    assert not alive.all()


def test_failure_on_land_takes_back_everything_and_docks_are_harbours(bank):
    """Into the coast outside the harbours: ``"land"``, return 0. From a dock (a land
    node) the first steps inside its harbour are not a failure."""
    i = land_indices(bank)[0]
    f = bank.fields[i]
    water = bank.water(i)
    dock = water.docks[len(water.docks) // 2]
    j, k = np.nonzero(water.labels > 0)
    pts = np.stack([f.lon[k], f.lat[j]], axis=1)
    sea = pts[np.argmin(np.hypot(*(pts - dock).T))]
    out = math.atan2(*(sea - dock)[::-1])
    env = AUVInformativeEnv(field=f, start=dock, end=sea + 2 * (sea - dock), time_budget=3.0)
    env.reset(seed=0, options={"heading": out})
    assert f.land_at(dock)
    for _ in range(5):
        _, _, term, _, info = env.step(np.zeros(1))
        assert info["reason"] != "land"
    # straight into the land, no harbour
    inland = 2 * dock - sea
    env = AUVInformativeEnv(field=f, start=sea, end=sea + (sea - dock), harbour_radius=0.0)
    env.reset(seed=0, options={"heading": math.atan2(*(inland - sea)[::-1])})
    rewards, term = [], False
    while not term:
        _, r, term, _, info = env.step(np.zeros(1))
        rewards.append(r)
    assert info["reason"] == "land" and info["information"] > 0
    assert sum(rewards) == pytest.approx(0.0, abs=1e-12)
