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
