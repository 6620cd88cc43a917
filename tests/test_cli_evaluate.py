"""``auv-gym evaluate``'s benchmark tiers: the agent names, the oracle's share of the run
(the first legs of the SA missions, the settings with currents, cached solves), --all-legs."""

from __future__ import annotations

import argparse
import json
import zipfile
from pathlib import Path

import pytest

from baselines.cli import main
from baselines.cli.args import UsageError
from baselines.cli.evaluate import agent_paths, benchmark_settings, oracle_share
from baselines.evaluation import BENCHMARK_SETTINGS, shipped_missions

MODELS = Path(__file__).resolve().parents[1] / "baselines" / "models"


def test_agent_names_cover_the_builtins_and_every_shipped_model(tmp_path: Path) -> None:
    got = agent_paths("HJB,heading,compensating,PPO-*,oracle", None)
    shipped = sorted(MODELS.glob("ppo_*.zip"))
    assert list(got)[:3] == ["HJB", "heading-law", "compensating"] and list(got)[-1] == "oracle"
    ppo = {k: v for k, v in got.items() if k.startswith("PPO-")}
    assert list(ppo)[:2] == ["PPO-paper", "PPO-extended"]
    assert sorted(p for p in ppo.values() if p is not None) == shipped  # each once
    for name in ("ppo_zeta.zip", "ppo_extended.zip"):  # zip archives (the names are listed)
        with zipfile.ZipFile(tmp_path / name, "w") as zf:
            zf.writestr("data", "x")
    assert list(agent_paths("PPO-*", str(tmp_path))) == ["PPO-extended", "PPO-zeta"]
    for bad, match in (("HJB,hjb", "given twice"), ("PPO-*,PPO-zeta", "given twice"),
                       ("robot", "is not one of"), ("PPO-nope", "no model file")):  # fmt: skip
        with pytest.raises(UsageError, match=match):
            agent_paths(bad, str(tmp_path))


def test_benchmark_settings_include_the_strong_current_tier() -> None:
    assert benchmark_settings("a,b,c,d") == list(BENCHMARK_SETTINGS)
    assert benchmark_settings("d_strong_currents")[0].overrides["current_strength"] == 0.8


def _args(**kw: object) -> argparse.Namespace:
    base = {"all_legs": False, "oracle_legs": 2, "settings": "a,b,d", "oracle_settings": "b,c,d"}
    return argparse.Namespace(**{**base, **kw})


def test_the_oracle_runs_the_first_legs_of_the_sa_missions_in_its_settings_only() -> None:
    from baselines.evaluation import random_missions

    missions = {**shipped_missions(), **random_missions(1, 0)}
    settings = benchmark_settings("a,b,d")
    run, chosen, in_settings, note = oracle_share(_args(), missions, settings)
    sa = [m for m in missions if m.startswith("sa_")]
    assert chosen == {"oracle": [f"{m}_first2" for m in sa]}
    assert in_settings == {"oracle": ["b_gp_current", "d_strong_currents"]}
    for m in sa:  # the cut missions are the SA missions' first two legs, added for all
        assert (run[f"{m}_first2"].waypoints == missions[m].waypoints[:3]).all()
    assert set(missions) < set(run) and "first 2 legs" in note
    full = oracle_share(_args(all_legs=True), missions, settings)
    assert full[0] == missions and full[1] == {} and full[2] == {}
    with pytest.raises(UsageError, match="--oracle-settings 'b,c,d': none of them"):
        oracle_share(_args(settings="a"), missions, benchmark_settings("a"))


def test_cli_evaluate_with_the_oracle_caches_its_legs_and_reports_the_score(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import dataclasses

    from auv_gym.planning import Mission

    folder, cache, out = tmp_path / "missions", tmp_path / "cache", tmp_path / "report"
    folder.mkdir()
    whole = shipped_missions()["sa_paper_s0"].record
    dataclasses.replace(whole, waypoints=whole.waypoints[:3]).to_json(folder / "sa_short.json")
    assert isinstance(Mission.from_json(folder / "sa_short.json"), Mission)
    argv = ["evaluate", "--full", "--agents", "HJB,heading-law,oracle", "--missions-dir", str(folder),
            "--random", "0",
            "--episodes", "3", "--settings", "a,d", "--oracle-legs", "1", "--oracle-h", "0.05",
            "--oracle-n-theta", "32", "--oracle-cache-dir", str(cache), "--out", str(out),
            "--no-figures"]  # fmt: skip
    main(argv)
    err = capsys.readouterr().err
    assert err.count("oracle: leg") == 1 and "solved" in err  # one leg, one setting
    assert len(list(cache.glob("leg-*.npz"))) == 1
    summary = json.loads((out / "summary.json").read_text())
    cut = "sa_short_first1"
    assert summary["agent_missions"] == {"oracle": [cut]}
    assert summary["agent_settings"] == {"oracle": ["d_strong_currents"]}
    assert summary["fixed_current"] is True and list(summary["missions"]) == ["sa_short", cut]
    assert {s["setting"] for s in summary["scores"]} == {"d_strong_currents"}
    assert any("h = 0.05, 32 headings" in n for n in summary["run"]["notes"])
    table = (out / "table.md").read_text()
    assert "a chosen resolution h = 0.05" in table and "Normalised score" in table
    main([*argv, "--oracle-missions-only", "--out", str(tmp_path / "only")])  # cached now
    err = capsys.readouterr().err
    assert err.count("oracle: leg") == 1 and "loaded" in err
    assert len(list(cache.glob("leg-*.npz"))) == 1
    only = json.loads((tmp_path / "only" / "summary.json").read_text())
    assert list(only["missions"]) == [cut] and only["agent_missions"] == {}
    old = {(r["agent"], r["setting"], r["mission"]): r["cost"]["mean"] for r in summary["groups"]}
    mine = [g for g in only["groups"] if g["mission"] == cut]
    assert {g["agent"] for g in mine} == {"HJB", "heading-law", "oracle"}
    for g in mine:  # the same episodes as in the run with every mission
        assert g["cost"]["mean"] == old[(g["agent"], g["setting"], cut)]
