"""Held-out inputs of issue 16's classes found by a third fuzz round (each failed before
its fix): every registered env id pickles and deep-copies and the copy steps like the
original; render before reset is clear for every env; a report's trajectories.npz
carries the per-member checksum."""

from __future__ import annotations

import copy
import pickle
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from test_hjb_files_integrity import HEADER_EDITS, _edit_header, _member_names
from test_loaders_leg import _members, _zip

import auv_gym  # noqa: F401  (registers the env ids)
from auv_gym.fields import UncertaintyField

IDS = sorted(k for k in gym.registry if k.startswith("AUV"))


def _flat(obs: Any) -> list[np.ndarray]:
    if isinstance(obs, dict):
        return [np.asarray(obs[k]) for k in sorted(obs)]
    return [np.asarray(obs)]


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("clone", ["pickle", "deepcopy"])
def test_every_env_id_clones_and_the_clone_steps_like_the_original(env_id: str, clone: str) -> None:
    """AUVInformative-v0 and its tiers held closures (the field lookups): pickle raised
    AttributeError "Can't pickle local object 'vector_lookup.<locals>.lookup'"."""
    env = gym.make(env_id)
    env.reset(seed=5)
    twin = pickle.loads(pickle.dumps(env)) if clone == "pickle" else copy.deepcopy(env)
    actions = np.random.default_rng(1).uniform(-1, 1, (25, *env.action_space.shape))
    for a in actions.astype(env.action_space.dtype):
        out, out2 = env.step(a), twin.step(a)
        for x, y in zip(_flat(out[0]), _flat(out2[0]), strict=True):
            np.testing.assert_array_equal(x, y)
        assert out[1:4] == out2[1:4]
        if out[2] or out[3]:
            break


def test_a_field_pickles_and_answers_like_the_original() -> None:
    field = UncertaintyField.default()
    twin = pickle.loads(pickle.dumps(field))
    pts = np.random.default_rng(2).uniform(-1, 7, (200, 2))
    np.testing.assert_array_equal(twin(pts), field(pts))
    np.testing.assert_array_equal(twin.land_at(pts), field.land_at(pts))
    assert not twin.values.flags.writeable


@pytest.mark.parametrize("env_id", IDS)
def test_render_before_reset_is_clear_for_every_env(env_id: str) -> None:
    """The unwrapped AUVInformative env raised a bare NotImplementedError (no message)."""
    env = gym.make(env_id).unwrapped
    assert env.render() is None  # render_mode None: nothing to draw, before reset too


def _tracks_file(path: Path) -> Path:
    from types import SimpleNamespace

    from baselines.evaluation import save_trajectories

    rng = np.random.default_rng(4)
    ev = SimpleNamespace(
        trajectories={("hjb", "calm", "m0"): rng.normal(size=(30, 3)),
                      ("ppo", "calm", "m0"): rng.normal(size=(12, 3))},
        placements={("calm", "m0"): (1, 0.25, 3.5, 6), ("calm", "m1"): None},
    )  # fmt: skip
    return save_trajectories(ev, path)  # type: ignore[arg-type]


@pytest.mark.parametrize("edit", sorted(HEADER_EDITS))
def test_an_edited_header_of_a_report_trajectories_file_is_refused(
    tmp_path: Path, edit: str
) -> None:
    """trajectories.npz (auv-gym figures reads it) had no checksum: '<f8' -> '>f8' in the
    header of traj_0 or place_0 loaded garbage tracks and placements without error."""
    from baselines.evaluation.report import _load_tracks

    good = _tracks_file(tmp_path / "trajectories.npz")
    tracks, places = _load_tracks(good)
    assert places[("calm", "m0")] == (1, 0.25, 3.5, 6) and places[("calm", "m1")] is None
    refused = 0
    for member in _member_names(good):
        m = _members(good.read_bytes())
        edited = _edit_header(m[member], HEADER_EDITS[edit])
        if edited == m[member] or member.startswith("checksum"):
            continue
        m[member] = edited
        bad = tmp_path / f"bad_{member.replace('.', '_')}.npz"
        bad.write_bytes(_zip(m))
        with pytest.raises(ValueError, match=bad.name):
            _load_tracks(bad)
        refused += 1
    assert refused >= 3
    same = tmp_path / "same.npz"
    same.write_bytes(_zip(_members(good.read_bytes())))
    for key, track in _load_tracks(same)[0].items():
        np.testing.assert_array_equal(track, tracks[key])


@pytest.fixture(scope="module")
def small_solution() -> Any:
    from auv_gym.hjb import HJBConfig, solve_hjb

    return solve_hjb(HJBConfig(n_r=10, n_phi=8))


SIM_BAD = [
    ("r0", -1.0), ("r0", np.nan), ("phi0", "0.3"), ("phi0", np.inf), ("max_time", -1.0),
    ("max_time", np.inf), ("sigma", -0.05), ("sigma", np.nan), ("rng", 0),
]  # fmt: skip


@pytest.mark.parametrize(("name", "value"), SIM_BAD)
def test_simulate_feedback_refuses_bad_arguments_naming_them(
    small_solution: Any, name: str, value: Any
) -> None:
    """Before: r0 = -1, sigma = -0.05, max_time = -1 and phi0 = '0.3' ran and returned
    numbers (max_time = -1: zero cost, nothing reached); max_time = inf was an
    OverflowError, rng = 0 an AttributeError, sigma = NaN blamed 'r and phi'."""
    from auv_gym.hjb.relative.simulate import simulate_feedback

    args: dict[str, Any] = {"r0": 1.0, "phi0": 0.0, "n_episodes": 3, "dt": 0.1,
                            "rng": np.random.default_rng(0)}  # fmt: skip
    args[name] = value
    with pytest.raises(ValueError, match=name):
        simulate_feedback(small_solution, args.pop("r0"), args.pop("phi0"), **args)


def test_simulate_feedback_caps_memory_and_steps_before_allocating(small_solution: Any) -> None:
    """Before: n_episodes = 10**10 was a MemoryError (or swapping), max_time / dt = 1e18
    steps ran forever."""
    import tracemalloc

    from auv_gym.hjb.relative.simulate import simulate_feedback

    rng = np.random.default_rng(0)
    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match="n_episodes.*GiB"):
            simulate_feedback(small_solution, 1.0, 0.0, n_episodes=10**10, dt=0.1, rng=rng)
        with pytest.raises(ValueError, match="max_time / dt"):
            simulate_feedback(small_solution, 1.0, 0.0, n_episodes=2, dt=1e-9, rng=rng,
                              max_time=1e9)  # fmt: skip
        assert tracemalloc.get_traced_memory()[1] < 2**20
    finally:
        tracemalloc.stop()
    out = simulate_feedback(small_solution, np.float32(1.0), np.int64(0), n_episodes=np.int64(3),
                            dt=np.float32(0.1), rng=rng, max_time=np.int64(30))  # fmt: skip
    assert out.cost.shape == (3,) and np.all(out.cost > 0)


PEAKS_BAD = [
    ("resolution", 0.0), ("resolution", -0.1), ("resolution", 1e-6), ("n_peaks", 0),
    ("n_peaks", 10**9), ("sigma", -1.0), ("heights", (1.0, 0.5)), ("margin", 5.0),
    ("box", (8.0, 0.0, 0.0, 8.0)), ("box", (0.0, np.nan, 0.0, 8.0)), ("min_separation", -1.0),
]  # fmt: skip


@pytest.mark.parametrize(("name", "value"), PEAKS_BAD)
def test_random_peaks_field_refuses_bad_arguments_before_allocating(name: str, value: Any) -> None:
    """Before: resolution 0 was a ZeroDivisionError, 1e-6 and n_peaks = 10**9 a
    MemoryError; margin 5 (wider than half the box) placed peaks outside the box, reversed
    heights and a negative min_separation were used as given."""
    import tracemalloc

    from auv_gym.fields import random_peaks_field

    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match=name):
            random_peaks_field(np.random.default_rng(0), **{name: value})
        assert tracemalloc.get_traced_memory()[1] < 2**22
    finally:
        tracemalloc.stop()


def test_from_gaussians_and_the_planner_cap_their_arrays_before_allocating() -> None:
    from auv_gym.planning import plan_waypoints

    axis = np.linspace(0.0, 1.0, 20_000)
    with pytest.raises(ValueError, match="lon, lat, centers.*GiB"):
        UncertaintyField.from_gaussians(axis, axis, [[0.5, 0.5]] * 10, [1.0] * 10, [0.1] * 10)
    with pytest.raises(ValueError, match=r"n must be an integer \[2, 100000\]"):
        plan_waypoints(UncertaintyField.default(), n=10**9, method="greedy", seed=0)


def test_leaderboard_entries_refuse_a_fifo_without_blocking(tmp_path: Path) -> None:
    """A FIFO named *.json in the entries folder blocked `auv-gym leaderboard` forever in
    open() (load_entries read it with Path.read_text)."""
    import os
    import threading

    from baselines.leaderboard import load_entries

    fifo = tmp_path / "entry.json"
    os.mkfifo(fifo)
    box: dict[str, BaseException] = {}

    def run() -> None:
        try:
            load_entries(tmp_path)
        except BaseException as exc:  # noqa: BLE001 (reported below)
            box["exc"] = exc

    worker = threading.Thread(target=run, daemon=True)
    worker.start()
    worker.join(20.0)
    if worker.is_alive():  # unblock the reader, then fail
        os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        worker.join(5.0)
        pytest.fail("load_entries blocked on a FIFO")
    assert isinstance(box.get("exc"), ValueError), box
    assert "entry.json" in str(box["exc"]) and "FIFO" in str(box["exc"])


def test_a_lock_file_that_cannot_be_written_is_named_in_the_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Under a file-size limit (EFBIG) or a full disk, `auv-gym plan` said only
    'error: File too large [EFBIG]': the holder record's os.write had no file name."""
    import errno
    import os

    import auv_gym.files as files

    def full(fd: int, data: bytes) -> int:
        raise OSError(errno.EFBIG, os.strerror(errno.EFBIG))

    monkeypatch.setattr(files.os, "write", full)
    with pytest.raises(OSError) as info, files.exclusive_lock(tmp_path / "out" / "manifest.json"):
        pass
    assert info.value.errno == errno.EFBIG
    assert info.value.filename == str(files.lock_path(tmp_path / "out" / "manifest.json"))
    assert not (tmp_path / "out").exists()  # the folder it made is gone again


@pytest.mark.parametrize("flag", ["--reps", "--profile-reps"])
def test_aggregate_refuses_a_bootstrap_too_large_to_allocate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], flag: str
) -> None:
    """`auv-gym aggregate --reps 99999999999` was a numpy MemoryError traceback from inside
    rliable ("Unable to allocate 2.91 TiB"; --profile-reps: 73.5 TiB)."""
    from baselines.cli import main

    rows = [f"b,{a},{s},m{m},{v + 0.1 * s}" for m in range(2) for a, v, seeds in
            (("HJB", 0.0, (0,)), ("oracle", 1.0, (0,)), ("PPO", 0.4, (0, 1))) for s in seeds]  # fmt: skip
    table = tmp_path / "t.csv"
    table.write_text("setting,agent,seed,mission,score\n" + "\n".join(rows) + "\n")
    argv = ["aggregate", "--table", str(table), "--out", str(tmp_path / "agg"), "--no-plots",
            flag, "99999999999"]  # fmt: skip
    with pytest.raises(SystemExit) as info:
        main(argv)
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert info.value.code == 2 and len(err) == 1, err
    assert flag[2:].replace("-", "_") in err[0] and "1000000" in err[0]
    assert not (tmp_path / "agg").exists()


@pytest.mark.parametrize("method", ["paper", "adaptive", "greedy", "random"])
def test_a_mission_planned_from_numpy_scalars_saves_as_json(tmp_path: Path, method: str) -> None:
    """NumPy scalars were accepted but kept: AnnealingSchedule(t0=np.float32(50)) and
    d_r/v_r/chains/restarts/allow_land as np types ended in Mission.to_dict(), so
    Mission.to_json raised "TypeError: Object of type float32 is not JSON serializable"."""
    import dataclasses
    import json

    from auv_gym.planning import AnnealingSchedule, Mission, plan_waypoints

    base = dataclasses.asdict(AnnealingSchedule.short())
    sched = AnnealingSchedule(**{**base, "t0": np.float32(50.0), "max_attempts": np.int64(50),
                                 "max_successes": np.int64(5)})  # fmt: skip
    assert type(sched.t0) is float and type(sched.max_attempts) is int
    m = plan_waypoints(UncertaintyField.default(), n=np.int64(5), d_r=np.float32(0.3),
                       v_r=np.float16(2), seed=np.int64(0), schedule=sched, method=method,
                       chains=np.int64(2), restarts=np.int32(3), allow_land=np.bool_(True))  # fmt: skip
    m.to_json(tmp_path / "m.json")
    back = Mission.from_json(tmp_path / "m.json")
    np.testing.assert_array_equal(back.waypoints, m.waypoints)
    assert json.loads((tmp_path / "m.json").read_text())["v_r"] == 2.0
    with pytest.raises(ValueError, match="allow_land"):
        plan_waypoints(UncertaintyField.default(), n=5, seed=0, method=method, allow_land=1)
