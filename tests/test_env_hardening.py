"""Bad input to both environments: a clear error naming the field, and no state changed.

A reset that raises must leave the env exactly as it was: each test steps the env after
the failed reset beside a twin that never saw it, on the same seed and actions, and
requires identical observations, rewards and infos.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import auv_gym  # noqa: F401  (registers the env)
from auv_gym.envs.vector import AUVWaypointVectorEnv
from auv_gym.envs.waypoint import AUVWaypointEnv

N = 3
GP = {"current_model": "gradient", "current_grid_size": 64, "noise_chunk": 8}
FIELDS = ("action", "seed", "heading", "mission", "missions", "reset_mask", "config", "option",
          "current_placement")  # fmt: skip


def single(**kw: Any) -> AUVWaypointEnv:
    env = AUVWaypointEnv(**{**GP, **kw})
    env.reset(seed=7)
    return env


def vector(**kw: Any) -> AUVWaypointVectorEnv:
    env = AUVWaypointVectorEnv(num_envs=N, **{**GP, **kw})
    env.reset(seed=7)
    return env


def assert_same_run(a: Any, b: Any, steps: int = 12) -> None:
    """``a`` and ``b`` give identical transitions for the same actions."""
    shape = (N, 1) if isinstance(a, AUVWaypointVectorEnv) else (1,)
    rng = np.random.default_rng(0)
    for _ in range(steps):
        u = rng.uniform(-1, 1, shape).astype(np.float32)
        oa, ra, ta, tra, ia = a.step(u)
        ob, rb, tb, trb, ib = b.step(u)
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ra, rb)
        np.testing.assert_array_equal(ta, tb)
        np.testing.assert_array_equal(tra, trb)
        assert ia.keys() == ib.keys()
        for k in ia:
            np.testing.assert_array_equal(np.asarray(ia[k]), np.asarray(ib[k]))
        if isinstance(a, AUVWaypointEnv) and (ta or tra):
            break


def step_both(a: Any, b: Any, k: int = 5) -> None:
    shape = (N, 1) if isinstance(a, AUVWaypointVectorEnv) else (1,)
    for _ in range(k):
        a.step(np.full(shape, 0.2, dtype=np.float32))
        b.step(np.full(shape, 0.2, dtype=np.float32))


# -- a failed reset changes nothing ---------------------------------------------------
BAD_RESETS = [
    # a valid config change together with a later failing check (the case that used to
    # leave the new dt / bank / generator behind)
    ("leg 0 -> 1", 5, {"config": {"dt": 0.05}, "mission": [[0, 0], [9, 0]]}),
    ("r_max", 5, {"config": {"dt": 0.05, "r_max": 0.9}}),  # make-time mission now too long
    ("current_grid_spacing", 5, {"config": {"current_grid_spacing": 0.2}}),  # kernel unresolved
    ("heading", 5, {"config": {"sigma": 0.1}, "heading": "north"}),
    ("obs_mode", 5, {"config": {"obs_mode": "extended"}}),
    ("seed", 5.5, {"config": {"dt": 0.05}}),
    ("seed", -1, None),
    ("seed", True, None),
    ("mission waypoint coordinates", 5, {"mission": [[0, 0], [1e15, 0]]}),
    ("heading", 5, {"heading": np.inf}),
    ("unknown reset option", 5, {"mision": [[0, 0], [1, 0]]}),
    ("options must be a dict", 5, 5),
    ("sigmaa", 5, {"config": {"sigma": 0.1, "sigmaa": 1}}),
    ("dt", 5, {"config": {"dt": np.float32(np.nan)}}),
]


@pytest.mark.parametrize(("field", "seed", "options"), BAD_RESETS)
def test_failed_single_reset_changes_nothing(field: str, seed: Any, options: Any) -> None:
    mission = [[0, 0], [0.8, 0], [0.8, 0.6]]
    env, twin = single(mission=mission), single(mission=mission)
    step_both(env, twin)
    with pytest.raises(ValueError, match=field):
        env.reset(seed=seed, options=options)
    assert_same_run(env, twin)
    # and a good reset afterwards is the twin's
    env.reset(seed=11, options={"config": {"dt": 0.05}})
    twin.reset(seed=11, options={"config": {"dt": 0.05}})
    assert_same_run(env, twin)


VECTOR_BAD_RESETS = [
    *BAD_RESETS,
    ("seed", [1, 2], {"config": {"dt": 0.05}}),
    (r"seed\[2\]", [1, 2, 2.5], None),
    ("missions", 5, {"config": {"dt": 0.05}, "missions": 5}),
    ("heading", 5, {"config": {"dt": 0.05}, "heading": [0.0, 1.0]}),
    ("reset_mask", 5, {"reset_mask": [0, 1, 2]}),
    ("reset_mask", 5, {"reset_mask": np.array([True, False])}),
    ("full reset", 5, {"reset_mask": np.array([True, False, True]), "config": {"dt": 0.05}}),
    ("not both", 5, {"mission": [[0, 0], [1, 0]], "missions": [[[0, 0], [1, 0]]] * N}),
    (r"missions\[2\]", 5, {"missions": [[[0, 0], [1, 0]], [[0, 0], [1, 0]], [[0, 0]]]}),
]


@pytest.mark.parametrize(("field", "seed", "options"), VECTOR_BAD_RESETS)
def test_failed_vector_reset_changes_nothing(field: str, seed: Any, options: Any) -> None:
    mission = [[0, 0], [0.8, 0], [0.8, 0.6]]
    env, twin = vector(mission=mission), vector(mission=mission)
    step_both(env, twin)
    with pytest.raises(ValueError, match=field):
        env.reset(seed=seed, options=options)
    assert_same_run(env, twin)


# -- the cases, one by one ------------------------------------------------------
def test_vector_actions_are_checked_like_the_single_env() -> None:
    env = vector()
    for bad in (np.zeros((2, 2)), np.zeros((1, N)), 0.5, None, "0.5", np.zeros((N, 2))):
        with pytest.raises(ValueError, match=rf"action must .*\({N}, 1\)"):
            env.step(bad)
    with pytest.raises(ValueError, match="action must .*real"):
        env.step(np.zeros((N, 1)) + 0.5j)
    with pytest.raises(ValueError, match="action must .*real"):
        env.step(np.ones((N, 1), dtype=bool))
    twin = vector()
    env.step(np.full(N, 0.3))  # (num_envs,) is accepted, the same as (num_envs, 1)
    twin.step(np.full((N, 1), 0.3))
    assert_same_run(env, twin)


def test_single_env_refuses_strings_and_bools_as_actions() -> None:
    env = single()
    for bad in ("0.5", True, np.bool_(False), None, [True], np.array([1 + 1j])):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)
    twin = single()
    env.step(np.float32(0.25))  # any one real number works (NumPy scalars too)
    twin.step(np.array([0.25], dtype=np.float32))
    assert_same_run(env, twin)


def test_numpy_integers_for_num_envs_and_seeds() -> None:
    three: Any = np.int64(3)
    venv = gym.make_vec("AUVWaypoint-v0", num_envs=three, vectorization_mode="vector_entry_point")
    assert venv.num_envs == 3 and type(venv.num_envs) is int
    seed: Any = np.uint16(4)
    seeds: Any = [4, np.int32(5), 6]
    a, _ = venv.reset(seed=seed)
    b, _ = venv.reset(seed=seeds)
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="num_envs"):
        gym.make_vec("AUVWaypoint-v0", num_envs=True, vectorization_mode="vector_entry_point")


def test_vector_headings_and_masks() -> None:
    env = vector()
    _, info = env.reset(seed=1, options={"heading": np.array([0.1, 0.2, 0.3])})
    np.testing.assert_allclose(info["heading"], [0.1, 0.2, 0.3])
    _, info = env.reset(seed=1, options={"heading": np.float32(0.5)})
    np.testing.assert_allclose(info["heading"], float(np.float32(0.5)))
    x0 = info["x"].copy()
    env.step(np.zeros((N, 1)))
    _, info = env.reset(options={"reset_mask": np.array([False, True, False])})
    assert info["x"][1] == x0[1] and info["x"][0] != x0[0]


@pytest.mark.parametrize(
    "coord", [1e15, 1e16, -2e4, 10_000.001], ids=["1e15", "1e16", "-2e4", "just-over"]
)
def test_mission_coordinates_are_bounded(coord: float) -> None:
    env = single()
    with pytest.raises(ValueError, match=r"mission waypoint coordinates .*10000"):
        env.reset(options={"mission": [[coord, 0], [coord + 1, 0]]})
    with pytest.raises(ValueError, match=r"mission waypoint coordinates"):
        AUVWaypointEnv(mission=[[0, coord], [0, coord + 1]])


def test_vehicle_still_moves_at_the_coordinate_bound() -> None:
    """At |x| = 1e4 one step still moves the vehicle by v dt to ~1e-8 relative."""
    env = AUVWaypointEnv(sigma=0.0)
    env.reset(seed=0, options={"mission": [[1e4, -1e4], [1e4 - 1, -1e4]], "heading": 0.0})
    _, _, _, _, info = env.step(np.zeros(1, dtype=np.float32))
    dx = info["position"][0] - 1e4
    assert dx == pytest.approx(env.config.v * env.config.dt, rel=1e-8)


def test_missions_must_be_real_numbers() -> None:
    env = single()
    for bad in ("0,0;1,0", [["0", "0"], ["1", "0"]], [[True, False], [True, True]], 5):
        with pytest.raises(ValueError, match="mission"):
            env.reset(options={"mission": bad})


# -- property tests ---------------------------------------------------------------------
def _one_real(x: Any) -> float | None:
    """The documented single-env action rule, written independently: one real (not
    bool), finite number in any array-like; the result is clipped to [-1, 1]."""
    if x is None or isinstance(x, (str, bytes, bool, np.bool_)):
        return None
    try:
        a = np.asarray(x)
    except (TypeError, ValueError):
        return None
    if a.dtype.kind not in "iuf" or a.size != 1:
        return None
    u = float(a.item())
    return min(max(u, -1.0), 1.0) if math.isfinite(u) else None


finite_or_not = st.floats(allow_nan=True, allow_infinity=True, width=32)
action_inputs = st.one_of(
    finite_or_not,
    st.integers(-5, 5),
    st.booleans(),
    st.none(),
    st.text(max_size=3),
    st.lists(finite_or_not, max_size=4),
    st.lists(st.lists(finite_or_not, min_size=1, max_size=2), max_size=4),
    st.builds(
        lambda shape, dt, v: np.full(shape, v).astype(dt),
        st.sampled_from([(), (1,), (1, 1), (2,), (N,), (N, 1), (1, N), (N, 2), (2, 2)]),
        st.sampled_from([np.float32, np.float64, np.int64, np.uint8, bool, complex]),
        st.floats(-3, 3),
    ),
)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(action=action_inputs)
def test_single_env_any_action_works_as_documented_or_names_action(action: Any) -> None:
    env, twin = single(), single()
    want = _one_real(action)
    try:
        got = env.step(action)
    except (ValueError, TypeError) as exc:
        assert want is None, f"{action!r} should be accepted: {exc}"
        assert "action" in str(exc)
        assert_same_run(env, twin)  # a refused action changed nothing
        return
    assert want is not None, f"{action!r} was accepted"
    ref = twin.step(np.array([want], dtype=np.float64))
    np.testing.assert_array_equal(got[0], ref[0])
    assert got[1] == ref[1]


def _vector_rule(x: Any) -> np.ndarray | None:
    if x is None or isinstance(x, (str, bytes, bool, np.bool_)):
        return None
    try:
        a = np.asarray(x)
    except (TypeError, ValueError):
        return None
    if a.dtype.kind not in "iuf" or a.shape not in ((N, 1), (N,)):
        return None
    u = a.reshape(N).astype(np.float64)
    return np.clip(u, -1, 1) if np.isfinite(u).all() else None


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(action=action_inputs)
def test_vector_env_any_action_works_as_documented_or_names_action(action: Any) -> None:
    env, twin = vector(), vector()
    want = _vector_rule(action)
    try:
        got = env.step(action)
    except (ValueError, TypeError) as exc:
        assert want is None, f"{action!r} should be accepted: {exc}"
        assert "action" in str(exc)
        assert_same_run(env, twin)
        return
    assert want is not None, f"{action!r} was accepted"
    ref = twin.step(want.reshape(N, 1))
    np.testing.assert_array_equal(got[0], ref[0])
    np.testing.assert_array_equal(got[1], ref[1])


headings = st.one_of(
    st.floats(-10, 10),
    finite_or_not,
    st.text(max_size=2),
    st.booleans(),
    st.lists(st.floats(-4, 4), min_size=0, max_size=4),
)
missions = st.one_of(
    st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3)).map(list), min_size=1, max_size=4),
    st.just([[0.0, 0.0], [1e15, 0.0]]),
    st.just([[0.0, 0.0], [0.5, np.nan]]),
    st.integers(),
    st.text(max_size=3),
)
configs = st.dictionaries(
    st.sampled_from(["dt", "sigma", "r_max", "obs_mode", "current_grid_spacing", "noise"]),
    st.one_of(st.floats(-1, 5), st.sampled_from(["paper", "extended", True, None])),
    max_size=3,
)
placements = st.one_of(
    st.tuples(st.integers(-1, 16), st.floats(-0.5, 2.0), st.floats(-0.5, 2.0), st.integers(-1, 8)),
    st.tuples(st.integers(0, 15), st.floats(0, 1.5), st.floats(0, 1.5), st.integers(0, 7)),
    st.just((0, 0.0, 0.0)),
    st.text(max_size=4),
    st.just((0.0, 0.0, 0.0, 0)),
)
seeds = st.one_of(
    st.none(), st.integers(-2, 2**40), st.floats(0, 10), st.booleans(),
    st.lists(st.one_of(st.none(), st.integers(-1, 100)), min_size=N - 1, max_size=N + 1),
)  # fmt: skip
reset_options = st.one_of(
    st.none(),
    st.integers(),
    st.fixed_dictionaries(
        {},
        optional={
            "mission": missions,
            "missions": st.one_of(st.lists(missions, min_size=N, max_size=N), st.integers()),
            "heading": headings,
            "config": configs,
            "reset_mask": st.one_of(
                st.lists(st.booleans(), min_size=N, max_size=N),
                st.lists(st.integers(0, 2), min_size=N, max_size=N),
            ),
            "current_placement": placements,
            "current_placements": st.one_of(
                st.lists(placements, min_size=N, max_size=N), st.lists(placements, max_size=2)
            ),
            "bogus": st.none(),
        },
    ),
)


def _check_reset_outcome(env: Any, twin: Any, seed: Any, options: Any) -> None:
    try:
        env.reset(seed=seed, options=options)
    except (ValueError, TypeError) as exc:
        msg = str(exc)
        assert any(f in msg for f in FIELDS + ("dt", "sigma", "r_max", "current_grid")), msg
        assert_same_run(env, twin)
        return
    # accepted: the documented effects hold
    opts = options or {}
    cfg = env.episode_config
    for k, v in (opts.get("config") or {}).items():
        assert getattr(cfg, k) == v
    heading = opts.get("heading")
    if isinstance(env, AUVWaypointEnv) and heading is not None:
        h = (float(heading) + math.pi) % (2 * math.pi) - math.pi
        assert env._state.theta == pytest.approx(h, abs=1e-12)
    if isinstance(env, AUVWaypointEnv) and opts.get("mission") is not None:
        np.testing.assert_array_equal(env.waypoints, np.asarray(opts["mission"], dtype=float))
    fixed = opts.get("current_placement") if isinstance(env, AUVWaypointEnv) else None
    if fixed is not None:
        assert env.current_placement == tuple(fixed)
    many = opts.get("current_placements") if isinstance(env, AUVWaypointVectorEnv) else None
    if many is not None:
        got = env.current_placements
        assert got is not None
        for i, p in enumerate(many):
            assert tuple(float(a[i]) for a in got) == tuple(float(c) for c in p)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=seeds, options=reset_options)
def test_single_reset_works_as_documented_or_changes_nothing(seed: Any, options: Any) -> None:
    if isinstance(options, dict):
        drop = ("missions", "reset_mask", "current_placements")
        options = {k: v for k, v in options.items() if k not in drop}
    env, twin = single(), single()
    step_both(env, twin, 3)
    _check_reset_outcome(env, twin, seed, options)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=seeds, options=reset_options)
def test_vector_reset_works_as_documented_or_changes_nothing(seed: Any, options: Any) -> None:
    if isinstance(options, dict):
        options = {k: v for k, v in options.items() if k != "current_placement"}
    env, twin = vector(), vector()
    step_both(env, twin, 3)
    _check_reset_outcome(env, twin, seed, options)


def test_reset_option_names_have_one_home_and_no_alias() -> None:
    """``options`` re-exported ``episode_config``, ``check_heading`` and the option names
    from ``common`` ("their old home"); now they live in ``options`` only."""
    from auv_gym.envs import WorldState, common, options

    assert options.RESET_OPTIONS == ("mission", "heading", "config", "current_placement")
    assert options.episode_config.__module__ == options.check_heading.__module__ == options.__name__
    for name in ("episode_config", "check_heading", "RESET_OPTIONS", "VECTOR_RESET_OPTIONS",
                 "MAKE_ONLY_FIELDS"):  # fmt: skip
        assert not hasattr(common, name), name
    assert WorldState is common.WorldState
