"""Multi-seed learning curves (baselines.aggregate.curves, scripts/figure_learning.py) on
synthetic run folders: grouping, the mean and band against a hand computation, the wall
time interpolation, seeds on different evaluation steps, overwrite refusal, missing files."""

from __future__ import annotations

import csv
import importlib.util
import json
import math
import statistics
from pathlib import Path

import numpy as np
import pytest

from baselines.aggregate import curves
from baselines.aggregate.curves import (
    combine,
    group_runs,
    load_run,
    run_info,
    wall_clock,
    write_curves,
)

SCRIPT = Path(__file__).resolve().parent.parent / "scripts" / "figure_learning.py"


def _script():
    spec = importlib.util.spec_from_file_location("figure_learning", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def make_run(
    root: Path,
    name: str,
    *,
    preset: str = "paper",
    seed: int = 0,
    algo: str = "ppo",
    algo_field: bool = False,
    steps=(100, 200, 300),
    results=None,
    sidecars=None,
    final=None,
    rng=None,
) -> Path:
    """A run folder as the trainer writes it: args.json, eval/evaluations.npz, sidecars
    ``checkpoints/<algo>_<n>_steps.json`` ``{steps: wall}``, ``model.json`` ``(steps, wall)``."""
    run = root / name
    (run / "eval").mkdir(parents=True)
    (run / "checkpoints").mkdir()
    args = {"preset": preset, "seed": seed, **({"algo": algo} if algo_field else {})}
    (run / "args.json").write_text(json.dumps({"args": args, "hyperparams": {}}))
    steps = np.asarray(steps)
    if results is None:
        results = (rng or np.random.default_rng(seed)).normal(-8.0, 0.5, (steps.size, 4))
    np.savez(run / "eval" / "evaluations.npz", timesteps=steps, results=np.asarray(results),
             ep_lengths=np.ones_like(results))  # fmt: skip
    for n, wall in (sidecars or {}).items():
        meta = {"num_timesteps": n, "wall_time_s": wall}
        (run / "checkpoints" / f"{algo}_{n}_steps.json").write_text(json.dumps(meta))
    if final is not None:
        rec = {"preset": preset, "seed": seed, "total_timesteps": final[0],
               "wall_time_s": final[1]}  # fmt: skip
        (run / "model.json").write_text(json.dumps(rec))
    return run


def test_runs_are_grouped_by_algorithm_and_preset_seeds_ascending(tmp_path):
    runs = [
        make_run(tmp_path, "ppo-paper-s2", seed=2),
        make_run(tmp_path, "ppo-paper-s0", seed=0),
        make_run(tmp_path, "sac-paper-s1", seed=1, algo="sac", algo_field=True),
        # no algo field: named by its sidecars sac_<n>_steps.json
        make_run(tmp_path, "sac-paper-s0", seed=0, algo="sac", sidecars={100: 3.0}),
        make_run(tmp_path, "ppo-extended-s0", preset="extended", seed=0),
        make_run(tmp_path, "td3-paper-s0", algo="td3", algo_field=True),
    ]
    assert run_info(runs[3]) == ("sac", "paper", 0)
    groups = group_runs(load_run(r) for r in runs)
    assert list(groups) == [("ppo", "paper"), ("sac", "paper"), ("ppo", "extended"),
                            ("td3", "paper")]  # fmt: skip
    assert [r.seed for r in groups[("ppo", "paper")]] == [0, 2]
    assert [r.run.name for r in groups[("sac", "paper")]] == ["sac-paper-s0", "sac-paper-s1"]
    twin = make_run(tmp_path, "again-ppo-paper-s0", seed=0)
    with pytest.raises(ValueError, match="seed 0 twice.*ppo-paper-s0.*again-ppo-paper-s0"):
        group_runs(load_run(r) for r in [runs[1], twin])


def test_a_run_recorded_before_the_preset_rename_is_refused_naming_the_key(tmp_path):
    old = make_run(tmp_path, "ppo-paper-s0")
    (old / "args.json").write_text(json.dumps({"args": {"setting": "paper", "seed": 0}}))
    with pytest.raises(ValueError, match="args.json: key 'args.setting' was renamed 'preset'"):
        run_info(old)
    rec = make_run(tmp_path, "ppo-paper-s1", seed=1, final=(300, 9.0))
    (rec / "model.json").write_text(json.dumps({"setting": "paper", "seed": 1}))
    with pytest.raises(ValueError, match="model.json: key 'setting' was renamed 'preset'"):
        run_info(rec)


def _hand_mean(rows):
    return sum(rows) / len(rows)


@pytest.mark.parametrize("band", ["minmax", "se"])
def test_mean_and_band_equal_a_hand_computation(tmp_path, band):
    rng = np.random.default_rng(11)
    res = {s: rng.normal(-8.0 + 0.3 * s, 1.0, (3, 5)) for s in (0, 1, 4)}
    runs = [load_run(make_run(tmp_path, f"r{s}", seed=s, results=res[s])) for s in res]
    g = combine(runs, band)
    for j in range(3):
        per_seed = [_hand_mean([float(x) for x in res[s][j]]) for s in res]
        m = _hand_mean(per_seed)
        if band == "minmax":
            lo, hi = min(per_seed), max(per_seed)
        else:
            se = statistics.stdev(per_seed) / math.sqrt(3)
            lo, hi = m - se, m + se
        assert g.mean[j] == pytest.approx(m, rel=1e-12)
        assert g.low[j] == pytest.approx(lo, rel=1e-12)
        assert g.high[j] == pytest.approx(hi, rel=1e-12)
        assert g.returns[:, j] == pytest.approx(per_seed, rel=1e-12)
    # the per-run SE over episodes (the one-run panel): ddof 1
    assert runs[0].se[1] == pytest.approx(statistics.stdev(res[0][1]) / math.sqrt(5))
    assert not g.interpolated.any()


def test_se_band_of_one_seed_is_undefined_not_zero(tmp_path):
    g = combine([load_run(make_run(tmp_path, "r0"))], "se")
    assert np.isnan(g.low).all() and np.isnan(g.high).all()
    assert np.array_equal(combine([load_run(tmp_path / "r0")]).low, g.mean)


def test_wall_time_is_interpolated_in_the_recorded_pairs_and_not_extrapolated(tmp_path):
    # pairs (0, 0), (100, 10), (200, 30), model.json (300, 40); evaluations at 50..350
    a = make_run(tmp_path, "a", seed=0, steps=(50, 150, 250, 350),
                 sidecars={100: 10.0, 200: 30.0}, final=(300, 40.0))  # fmt: skip
    b = make_run(tmp_path, "b", seed=1, steps=(50, 150, 250, 350),
                 sidecars={100: 20.0, 200: 40.0, 300: 50.0, 400: 60.0})  # fmt: skip
    clock = wall_clock(a)
    assert clock[0].tolist() == [0, 100, 200, 300] and clock[1].tolist() == [0, 10, 30, 40]
    g = combine([load_run(a), load_run(b)])
    assert g.wall[0, :3].tolist() == pytest.approx([5.0, 20.0, 35.0])
    assert math.isnan(g.wall[0, 3])  # 350 is past a's last record (300)
    assert g.wall[1].tolist() == pytest.approx([10.0, 30.0, 45.0, 55.0])
    assert g.wall_mean[:3].tolist() == pytest.approx([7.5, 25.0, 40.0])
    assert math.isnan(g.wall_mean[3])


def test_wall_clock_reads_only_the_runs_algorithm_and_the_best_model_sidecar(tmp_path):
    run = make_run(tmp_path, "sac-s0", algo="sac", algo_field=True, sidecars={100: 7.0})
    (run / "checkpoints" / "ppo_200_steps.json").write_text('{"num_timesteps": 200, '
                                                            '"wall_time_s": 99}')  # fmt: skip
    (run / "eval" / "best_model.json").write_text('{"num_timesteps": 300, "wall_time_s": 12}')
    r = load_run(run)
    assert r.clock[0].tolist() == [0, 100, 300] and r.clock[1].tolist() == [0, 7, 12]


def test_seeds_on_different_steps_are_interpolated_on_their_common_range(tmp_path):
    r0 = make_run(tmp_path, "s0", seed=0, steps=(100, 200, 300), results=[[1.0], [3.0], [5.0]])
    r1 = make_run(tmp_path, "s1", seed=1, steps=(150, 250, 350), results=[[0.0], [2.0], [8.0]])
    g = combine([load_run(r0), load_run(r1)])
    assert g.steps.tolist() == [150, 200, 250, 300]
    # s0 at 150, 250: halfway (2, 4); s1 at 200: 1, at 300: 5
    assert g.returns.tolist() == [[2.0, 3.0, 4.0, 5.0], [0.0, 1.0, 2.0, 5.0]]
    assert g.interpolated.tolist() == [True, True, True, True]
    # a shorter seed (still training) truncates the grid, nothing interpolated
    r2 = make_run(tmp_path, "s2", seed=2, steps=(100, 200), results=[[0.0], [1.0]])
    g = combine([load_run(r0), load_run(r2)])
    assert g.steps.tolist() == [100, 200] and not g.interpolated.any()
    assert g.mean.tolist() == [0.5, 2.0]
    assert "cut to the steps every seed reached" in curves._label(g)
    assert "cut" not in curves._label(combine([load_run(r0)]))
    r3 = make_run(tmp_path, "s3", seed=3, steps=(400, 500))
    with pytest.raises(ValueError, match="do not overlap"):
        combine([load_run(r0), load_run(r3)])


def test_write_curves_files_csv_columns_and_overwrite_refusal(tmp_path, capsys):
    rng = np.random.default_rng(3)
    runs = [make_run(tmp_path / "runs", f"ppo-paper-s{s}", seed=s, rng=rng,
                     sidecars={100: 1.0 + s, 300: 3.0 + s}) for s in (0, 1)]  # fmt: skip
    runs.append(make_run(tmp_path / "runs", "sac-paper-s0", algo="sac", algo_field=True, rng=rng))
    runs.append(make_run(tmp_path / "runs", "ppo-extended-s0", preset="extended", rng=rng))
    out = tmp_path / "fig"
    paths = write_curves(runs, out, band="se")
    assert sorted(p.name for p in out.iterdir()) == [
        "learning_extended.png", "learning_paper.png", "learning_ppo_extended.csv",
        "learning_ppo_paper.csv", "learning_sac_paper.csv"]  # fmt: skip
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in out.glob("*.png"))
    rows = list(csv.DictReader(open(paths["csv:ppo:paper"], encoding="utf-8")))
    g = combine([load_run(r) for r in runs[:2]], "se")
    assert [int(r["timesteps"]) for r in rows] == [100, 200, 300]
    assert [float(r["seed1_return"]) for r in rows] == pytest.approx(g.returns[1].tolist())
    assert [float(r["band_low_se"]) for r in rows] == pytest.approx(g.low.tolist())
    assert [float(r["wall_time_s_mean"]) for r in rows] == pytest.approx([1.5, 2.5, 3.5])
    before = paths["png:paper"].read_bytes()
    mod = _script()
    argv = [*map(str, runs), "--out-dir", str(out)]
    assert mod.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "exists; pass --force" in err
    assert paths["png:paper"].read_bytes() == before
    assert mod.main([*argv, "--force", "--band", "minmax"]) == 0
    assert "band_low_minmax" in paths["csv:ppo:paper"].read_text(encoding="utf-8")


def test_a_missing_file_is_one_error_naming_it_and_nothing_is_written(tmp_path, capsys):
    good = make_run(tmp_path, "ppo-paper-s0")
    bad = make_run(tmp_path, "ppo-paper-s1", seed=1)
    (bad / "eval" / "evaluations.npz").unlink()
    out = tmp_path / "fig"
    mod = _script()
    assert mod.main([str(good), str(bad), "--out-dir", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(bad / "eval" / "evaluations.npz") in err
    assert not out.exists()
    (good / "args.json").unlink()
    assert mod.main([str(good), "--out-dir", str(out)]) == 2
    assert str(good / "args.json") in capsys.readouterr().err
    assert mod.main([str(bad), str(tmp_path / "nothing"), "--out", "x.png"]) == 2
    assert "--out-dir" in capsys.readouterr().err


def test_one_run_use_still_writes_its_figure_and_refuses_to_overwrite(tmp_path, capsys):
    run = make_run(tmp_path, "ppo-paper-s0", sidecars={100: 1.0, 200: 2.0}, final=(300, 3.0))
    png = tmp_path / "one.png"
    mod = _script()
    assert mod.main([str(run), "--out", str(png), "--reference", "blind=-8"]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert mod.main([str(run), "--out", str(png)]) == 2
    assert f"{png} exists" in capsys.readouterr().err
