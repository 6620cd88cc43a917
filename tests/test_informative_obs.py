"""AUVInformative-v0's observation (docs/MODEL.md §6) against a brute-force recomputation
from the recorded sites: the remaining-information raster, the global map and the
egocentric patch, cell by cell in plain loops over the vehicles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auv_gym.envs.informative_obs import HEADING_BINS
from auv_gym.envs.informative_vector import AUVInformativeVectorEnv


def remaining(env, i):
    """R of vehicle ``i``'s field at the cell centres, 0 where a site is within ``d_r``
    (land and zero cells unchanged)."""
    c = env.core
    raster = env.fields.raster[c.field[i]].copy()
    cx, cy = env.fields.centres
    for sx, sy in c.sites[i, : c.count[i]]:
        near = np.hypot(cx - sx, cy - sy) <= env.config.d_r
        raster[near & (raster > 0)] = 0.0
    return raster


def patch(env, i, raster):
    """The k x k patch of vehicle ``i``: the raster cell nearest each patch point, the
    point's offset rotated by the centre of the heading's bin (-1 off the box)."""
    c, cfg = env.core, env.config
    (h, w), (cw, chh) = env.fields.shape, env.fields.cell
    x0, _, y0, _ = env.fields.bounds
    j0 = min(max(math.floor((c.y[i] - y0) / chh), -1), h)
    i0 = min(max(math.floor((c.x[i] - x0) / cw), -1), w)
    b = min(max(int((c.theta[i] + math.pi) * (HEADING_BINS / (2 * math.pi))), 0), HEADING_BINS - 1)
    th = (b + 0.5) * (2 * math.pi / HEADING_BINS) - math.pi
    k, s = cfg.patch_size, cfg.patch_spacing
    out = np.full((k, k), -1.0, dtype=np.float32)
    for a in range(k):
        for q in range(k):
            fwd, left = (a - (k - 1) / 2) * s, (q - (k - 1) / 2) * s
            di = round((fwd * math.cos(th) - left * math.sin(th)) / cw)
            dj = round((fwd * math.sin(th) + left * math.cos(th)) / chh)
            jj, ii = j0 + dj, i0 + di
            if 0 <= jj < h and 0 <= ii < w:
                out[a, q] = raster[jj, ii]
    return out


def check(env, obs):
    c, cfg = env.core, env.config
    g, b = cfg.map_size, cfg.map_block
    got_remaining = env.remaining_information()
    for i in range(env.num_envs):
        raster = remaining(env, i)
        assert np.array_equal(got_remaining[i], raster)
        want_map = raster.reshape(1, g, b, g, b).mean(axis=(2, 4))[0]
        assert np.array_equal(obs["map"][i, 0], want_map)
        assert np.array_equal(obs["patch"][i, 0], patch(env, i, raster))
        r = math.hypot(c.end[i, 0] - c.x[i], c.end[i, 1] - c.y[i])
        assert obs["state"][i, 0] == np.float32(r)
        assert obs["state"][i, 7] == np.float32(math.cos(c.theta[i]))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"field": "random", "time_budget": 25.0},
        {"field": "default", "d_r": 0.7, "map_block": 2, "map_size": 24},
    ],
)
def test_observation_equals_brute_force(kwargs):
    n = 12
    env = AUVInformativeVectorEnv(n, obs_type="dict", **kwargs)
    obs, _ = env.reset(seed=3)
    check(env, obs)
    rng = np.random.default_rng(8)
    sites = ends = 0
    for t in range(1, 901):
        a = rng.uniform(-1, 1, (n, 1)).astype(np.float32)
        obs, _, term, _, info = env.step(a)
        ends += int(term.sum())
        if t % 60 == 0:
            check(env, obs)
            sites = max(sites, int(info["measurements"].max()))
    # power: sites were added (the map and patch changed) and episodes restarted
    assert sites >= 3 and ends >= 1
