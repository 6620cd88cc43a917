"""Env and API edges: one numeric coercion rule for every array input (actions, missions,
observations), a GP-current env that pickles and steps like the original, render before
reset, and the AUV_GYM_DEBUG switch."""

from __future__ import annotations

import pickle
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401  (registers AUVWaypoint-v0)
from auv_gym.envs.common import coerce_mission
from auv_gym.envs.vector import AUVWaypointVectorEnv
from auv_gym.hjb import HJBConfig, HJBSolution
from auv_gym.validation import as_real, as_real_array
from baselines.classical import HeadingLawAgent
from baselines.hjb_agent import HJBAgent

GP: dict[str, Any] = {"current_model": "stream", "current_grid_size": 64, "current_bank_size": 3}
N = 3


def _agent() -> HJBAgent:
    cfg = HJBConfig(n_r=20, n_phi=16)
    r = np.linspace(cfg.delta, cfg.r_max, cfg.n_r + 1)[:, None]
    phi = np.linspace(-np.pi, np.pi, cfg.n_phi, endpoint=False)[None, :]
    control = np.clip(np.sin(phi) * (1.0 + r), -1.0, 1.0)
    return HJBAgent(HJBSolution.from_tables(cfg, np.zeros_like(control), control))


# (label, value of two elements, accepted?) -- the rule of as_real, element by element
PAIRS: list[tuple[str, Any, bool]] = [
    ("float64", np.array([0.7, -0.2]), True),
    ("int16", np.array([1, 0], dtype=np.int16), True),
    ("longdouble", np.array([0.7, -0.2], dtype=np.longdouble), True),
    ("object of floats", np.array([0.7, np.float32(-0.2)], dtype=object), True),
    ("list of NumPy scalars", [np.float16(0.5), np.int8(-1)], True),
    ("object with a bool", np.array([0.7, True], dtype=object), False),
    ("object with a str", np.array([0.7, "0.2"], dtype=object), False),
    ("object with None", np.array([0.7, None], dtype=object), False),
    ("str array", np.array(["0.7", "0.2"]), False),
    ("bool array", np.array([True, False]), False),
    ("complex", np.array([0.7 + 0j, 0.2]), False),
    ("bytearray", bytearray(b"\x01\x00"), False),
    ("memoryview", memoryview(b"\x01\x00"), False),
    ("bytes", b"\x01\x00", False),
]


def _element_rule(value: Any) -> bool:
    """The scalar rule applied to each element (an independent statement of the rule)."""
    if isinstance(value, (str, bytes, bytearray, memoryview)):
        return False
    items = value.tolist() if isinstance(value, np.ndarray) else list(value)
    if isinstance(value, np.ndarray) and value.dtype.kind not in "iufO":
        return False
    try:
        [as_real("x", v) for v in items]
    except ValueError:
        return False
    return True


@pytest.mark.parametrize(("label", "value", "ok"), PAIRS, ids=[p[0] for p in PAIRS])
def test_every_array_path_follows_the_one_rule(label: str, value: Any, ok: bool) -> None:
    """as_real_array, single and vector actions, missions and both agents' observations
    accept exactly the inputs whose elements as_real accepts, as the same float64 values.
    The old code took bytearray actions and observations, str / bool / complex
    observations, refused object arrays in the vector env and missions, and warned on a
    longdouble overflow."""
    assert _element_rule(value) == ok
    want = np.array([float(v) for v in (value.tolist() if isinstance(value, np.ndarray) else value)]) if ok else None  # fmt: skip
    single = gym.make("AUVWaypoint-v0").unwrapped
    single.reset(seed=1)
    twin = gym.make("AUVWaypoint-v0").unwrapped
    twin.reset(seed=1)
    vec = AUVWaypointVectorEnv(2)
    vec.reset(seed=1)
    vtwin = AUVWaypointVectorEnv(2)
    vtwin.reset(seed=1)
    agent, heading = _agent(), HeadingLawAgent()
    one = value[1:]  # the element that breaks the rule, where one does
    mission = np.stack([np.zeros(2), value], dtype=object) if isinstance(value, np.ndarray) else None  # fmt: skip
    calls = {
        "as_real_array": lambda: as_real_array("x", value),
        "single step": lambda: single.step(one)[0],
        "vector step": lambda: vec.step(value)[0],
        "agent": lambda: agent.predict(value)[0],
        "heading law": lambda: heading.predict(value)[0],
    }
    if mission is not None:
        calls["mission"] = lambda: coerce_mission(mission, single.config)
    got = {}
    for name, call in calls.items():
        if not ok:
            with pytest.raises(ValueError, match="action|observation|mission|x must"):
                call()
            continue
        got[name] = call()
        assert np.all(np.isfinite(np.asarray(got[name], dtype=np.float64))), name
    if ok:  # the same numbers as the float64 values
        assert want is not None
        np.testing.assert_array_equal(got["as_real_array"], want)
        np.testing.assert_array_equal(got["agent"], agent.predict(want)[0])
        np.testing.assert_array_equal(got["heading law"], heading.predict(want)[0])
        np.testing.assert_array_equal(got["single step"], twin.step(want[1:])[0])
        np.testing.assert_array_equal(got["vector step"], vtwin.step(want)[0])
        if mission is not None:
            np.testing.assert_array_equal(got["mission"], [[0.0, 0.0], want])


def test_a_longdouble_beyond_float64_is_refused_as_not_finite_without_a_warning() -> None:
    """The old vector env cast 1e4000 to float64 with an overflow RuntimeWarning."""
    big = np.array([np.longdouble("1e4000"), 0.1], dtype=np.longdouble)
    vec = AUVWaypointVectorEnv(2)
    vec.reset(seed=0)
    single = gym.make("AUVWaypoint-v0").unwrapped
    single.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for step, action in ((vec.step, big), (single.step, big[:1])):
            with pytest.raises(ValueError, match="finite"):
                step(action)


def test_bytearray_headings_are_refused_like_bytes() -> None:
    env = AUVWaypointVectorEnv(N)
    with pytest.raises(ValueError, match="heading"):
        env.reset(seed=0, options={"heading": bytearray(b"\x01\x02\x03")})


def _run(env: Any, actions: np.ndarray) -> list[Any]:
    out = []
    for a in actions:
        obs, rew, term, trunc, info = env.step(a)
        out.append((obs, rew, term, trunc, info["position"]))
        if term or trunc:
            out.append(env.reset(seed=4)[0])
    return out


def test_a_gp_current_env_pickles_and_the_copy_steps_like_the_original() -> None:
    """The old bank held an lru_cache, so pickle.dumps(env) raised PicklingError."""
    env = gym.make("AUVWaypoint-v0", obs_mode="patch", **GP)
    env.reset(seed=3)
    actions = np.random.default_rng(0).uniform(-1, 1, (40, 1)).astype(np.float32)
    env.step(actions[0])
    copy = pickle.loads(pickle.dumps(env))
    a, b = _run(env, actions), _run(copy, actions)
    for x, y in zip(a, b, strict=True):
        for u, v in zip(x if isinstance(x, tuple) else (x,), y if isinstance(y, tuple) else (y,), strict=True):  # fmt: skip
            np.testing.assert_array_equal(u, v)
    assert copy.unwrapped.current_bank is not env.unwrapped.current_bank


def test_async_vector_env_get_attr_returns_the_sub_envs() -> None:
    vec = gym.vector.AsyncVectorEnv([lambda: gym.make("AUVWaypoint-v0", **GP)] * 2)
    try:
        vec.reset(seed=0)
        envs = vec.get_attr("unwrapped")
        assert [type(e).__name__ for e in envs] == ["AUVWaypointEnv"] * 2
        assert envs[0].current_bank.size == 3
    finally:
        vec.close()


@pytest.mark.parametrize("mode", ["rgb_array", "human"])
def test_render_before_reset_names_reset(mode: str) -> None:
    env = gym.make("AUVWaypoint-v0", render_mode=mode).unwrapped
    with pytest.raises(RuntimeError, match=r"reset\(\)"):
        env.render()


@pytest.mark.parametrize(
    ("value", "debug"),
    [("0", False), ("", False), ("false", False), ("off", False), ("no", False),
     ("2", False), ("1", True), ("true", True), (" Yes ", True), ("ON", True)],
)  # fmt: skip
def test_only_a_true_auv_gym_debug_shows_the_traceback(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, value: str, debug: bool
) -> None:
    from baselines.cli import main

    monkeypatch.setenv("AUV_GYM_DEBUG", value)
    argv = ["evaluate", "--missions-dir", str(tmp_path / "none"), "--out", str(tmp_path / "o")]
    if debug:
        with pytest.raises(Exception, match="missions-dir"):
            main(argv)
    else:
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
