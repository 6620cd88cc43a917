"""The shipped trained models' public accessor: ``baselines.SHIPPED_MODELS`` and
``baselines.load_shipped(name)``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import baselines

MODELS = Path(__file__).resolve().parents[1] / "baselines" / "models"
#: Observation size of each mode (paper: r, phi; extended: 11; patch: 11 + 2 * 5 * 5).
OBS_DIM = {"paper": 2, "extended": 11, "patch": 61}


def test_the_table_lists_every_shipped_zip_and_nothing_else() -> None:
    on_disk = {p.relative_to(MODELS).with_suffix("").as_posix() for p in MODELS.rglob("*.zip")}
    assert set(baselines.SHIPPED_MODELS) == on_disk
    for name, model in baselines.SHIPPED_MODELS.items():
        assert model.name == name and model.path.is_file()


@pytest.mark.parametrize("name", sorted(baselines.SHIPPED_MODELS))
def test_each_entry_matches_its_training_record(name: str) -> None:
    model = baselines.SHIPPED_MODELS[name]
    record = json.loads(model.path.with_suffix(".json").read_text(encoding="utf-8"))
    assert model.record == record
    informative = record.get("env_id", "").startswith("AUVInformative")
    assert model.obs_mode == ("informative" if informative else record["env_kwargs"]["obs_mode"])
    assert record.get("algo", "ppo") == model.algo


@pytest.mark.parametrize("name", ["ppo_paper", "ppo_patch", "best/sac_paper", "best/td3_extended"])
def test_load_shipped_gives_the_sb3_model_acting_on_its_observation(name: str) -> None:
    entry = baselines.SHIPPED_MODELS[name]
    model = baselines.load_shipped(name)
    assert type(model).__name__ == entry.algo.upper()
    assert model.observation_space.shape == (OBS_DIM[entry.obs_mode],)
    obs = np.zeros((3, OBS_DIM[entry.obs_mode]), dtype=np.float32)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (3, 1) and np.all(np.abs(action) <= 1.0)


@pytest.mark.parametrize("bad", ["ppo_nope", "ppo_paper.zip", "best", "", None, 3])
def test_an_unknown_name_is_refused_with_the_list_of_names(bad: object) -> None:
    with pytest.raises(ValueError, match="no shipped model named") as info:
        baselines.load_shipped(bad)  # type: ignore[arg-type]
    for name in baselines.SHIPPED_MODELS:
        assert name in str(info.value)


def test_no_shipped_record_carries_the_old_setting_key() -> None:
    """Since v0.1.0 a record names its training YAML entry ``preset`` ("setting" is an
    evaluation tier); an old record is refused naming the key, not read silently."""
    for name, model in baselines.SHIPPED_MODELS.items():
        rec = model.record
        assert "setting" not in rec and "setting" not in rec["hyperparams"], name
        assert rec["preset"] == rec["hyperparams"]["preset"] == Path(name).name.split("_", 1)[1]


def test_a_record_with_the_old_setting_key_is_refused_naming_it(tmp_path: Path) -> None:
    src = baselines.SHIPPED_MODELS["ppo_paper"]
    rec = src.record
    old = {("setting" if k == "preset" else k): v for k, v in rec.items()}
    (tmp_path / "ppo_paper.json").write_text(json.dumps(old), encoding="utf-8")
    model = baselines.ShippedModel("ppo_paper", "ppo", "paper", tmp_path / "ppo_paper.zip")
    with pytest.raises(ValueError, match="key 'setting' was renamed 'preset'"):
        _ = model.record
    nested = {**rec, "hyperparams": {"setting": "paper"}}
    (tmp_path / "ppo_paper.json").write_text(json.dumps(nested), encoding="utf-8")
    with pytest.raises(ValueError, match="key 'hyperparams.setting' was renamed 'preset'"):
        _ = model.record
