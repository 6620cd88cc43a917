"""The CLI against failing disks, concurrent runs, special files and bad aggregate input
(issue 16, items 7, 8, 10, 13, 14, 15): no lost report, no lost manifest entry, no hang,
one line and exit status 2 for every ``OSError``."""

from __future__ import annotations

import errno
import json
import os
import subprocess
import sys
import threading
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from baselines.cli import main
from baselines.cli.args import UsageError
from baselines.cli.evaluate import agent_paths

REPO = Path(__file__).resolve().parent.parent
#: A cheap full evaluation: the blind HJB on one random mission, one episode, no figures.
EVALUATE = ["evaluate", "--full", "--agents", "HJB", "--max-sa", "0", "--random", "1", "--episodes", "1",
            "--settings", "a", "--no-figures", "--quiet"]  # fmt: skip


def _os_error(code: int, path: object = None) -> OSError:
    return OSError(code, os.strerror(code), *([] if path is None else [str(path)]))


def _status(argv: list[str]) -> int:
    try:
        main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(lines) == 1, lines
    return lines[0]


def _cli(
    args: list[str], cwd: Path, timeout: float = 90, **env: str
) -> subprocess.CompletedProcess[str]:
    full = {**os.environ, "PYTHONPATH": str(REPO), **env}
    full.pop("AUV_GYM_DEBUG", None)
    try:
        return subprocess.run([sys.executable, "-m", "baselines.cli", *args], cwd=cwd, env=full,
                              capture_output=True, text=True, timeout=timeout,
                              stdin=subprocess.DEVNULL)  # fmt: skip
    except subprocess.TimeoutExpired:
        pytest.fail(f"auv-gym {' '.join(args)} still running after {timeout} s (it hangs)")


# -- 7. a failed write leaves the old report ---------------------------------------------------
def test_a_failed_evaluate_force_leaves_the_old_report_byte_for_byte(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import baselines.evaluation.report as report

    out = tmp_path / "rep"
    out.mkdir()
    old = {"summary.json": b'{"old": true}\n', "table.md": b"# the old report\n",
           "episodes.csv": b"agent\nHJB\n", "fig6_gone.png": b"a figure of the old report",
           "notes.txt": b"the user's own file"}  # fmt: skip
    for name, data in old.items():
        (out / name).write_bytes(data)
    real = report.write_atomic

    def disk_full_midway(path: Any, write: Callable[[Any], Any]) -> Path:
        def half(fh: Any) -> None:  # table.md, episodes.csv, summary.json are written by now
            fh.write(b"PK\x03\x04 the first bytes of the archive")
            raise _os_error(errno.ENOSPC)

        return real(path, half)

    monkeypatch.setattr(report, "write_atomic", disk_full_midway)  # trajectories.npz
    assert _status([*EVALUATE, "--out", str(out), "--force"]) == 2
    line = _one_line(capsys)
    assert "No space left on device" in line and "trajectories.npz" in line, line
    assert {p.name: p.read_bytes() for p in out.iterdir()} == old  # no staging folder, no lock
    monkeypatch.setattr(report, "write_atomic", real)
    assert _status([*EVALUATE, "--out", str(out), "--force"]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"summary.json", "trajectories.npz", "notes.txt"} <= names
    assert "fig6_gone.png" not in names  # the old report's own files went with it
    assert (out / "notes.txt").read_bytes() == old["notes.txt"]
    assert json.loads((out / "summary.json").read_text())["run"]["command"].endswith("--force")
    # 13: a read-only file system under `figures`: one line naming the file and the reason
    import baselines.evaluation.figures as figures

    def read_only(path: Any, write: Any) -> None:
        raise _os_error(errno.EROFS, path)

    monkeypatch.setattr(figures, "write_atomic", read_only)
    assert _status(["figures", str(out)]) == 2
    line = _one_line(capsys)
    assert "Read-only file system" in line and "EROFS" in line and "fig6_random_0.png" in line, line


# -- 8. concurrent runs into one folder -------------------------------------------------------
def _threads(argvs: list[list[str]]) -> list[int]:
    codes: list[int] = [-1] * len(argvs)

    def run(i: int) -> None:
        codes[i] = _status(argvs[i])

    threads = [threading.Thread(target=run, args=(i,)) for i in range(len(argvs))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    return codes


def test_two_concurrent_evaluates_into_one_folder_one_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import baselines.cli.evaluate as cli_evaluate

    out = tmp_path / "rep"
    barrier = threading.Barrier(2, timeout=120)
    real = cli_evaluate.build_agents

    def checked_together(*args: Any, **kwargs: Any) -> Any:
        barrier.wait()  # both runs have passed every check; now they race for the folder
        return real(*args, **kwargs)

    monkeypatch.setattr(cli_evaluate, "build_agents", checked_together)
    codes = _threads([[*EVALUATE, "--out", str(out), "--seed", str(s)] for s in (0, 1)])
    assert sorted(codes) == [0, 2], codes
    line = _one_line(capsys)
    assert str(out) in line and ("another auv-gym command" in line or "--force" in line), line
    winner = codes.index(0)
    assert json.loads((out / "summary.json").read_text())["seed"] == winner


def test_concurrent_plans_into_one_folder_keep_every_mission_in_the_manifest(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import auv_gym.planning as planning

    barrier = threading.Barrier(4, timeout=120)
    real = planning.plan_waypoints

    def planned_together(*args: Any, **kwargs: Any) -> Any:
        mission = real(*args, **kwargs)
        barrier.wait()  # every run has read the folder and planned; now they all write
        return mission

    monkeypatch.setattr(planning, "plan_waypoints", planned_together)
    base = ["plan", "--method", "greedy", "--n", "3", "--count", "1", "--out", str(tmp_path)]
    codes = _threads([[*base, "--seed", s] for s in ("0", "1", "2", "0")])
    assert sorted(codes) == [0, 0, 0, 2], codes  # the second seed-0 run may not replace the first
    assert "sa_greedy_s0.json" in _one_line(capsys)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    listed = sorted(m["name"] for m in manifest["missions"])
    assert listed == ["sa_greedy_s0", "sa_greedy_s1", "sa_greedy_s2"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "manifest.json", "sa_greedy_s0.json", "sa_greedy_s1.json", "sa_greedy_s2.json"
    ]  # fmt: skip


# -- 10. special files are refused at once ----------------------------------------------------
def _fifo(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("case", ["missions-dir", "hyperparams", "manifest", "sweep-spec"])
def test_a_fifo_is_refused_in_one_line_instead_of_blocking(case: str, tmp_path: Path) -> None:
    if case == "missions-dir":
        fifo = _fifo(tmp_path / "missions" / "sa_pipe.json")
        args = [*EVALUATE, "--max-sa", "1", "--missions-dir", str(fifo.parent), "--out",
                str(tmp_path / "rep")]  # fmt: skip
    elif case == "hyperparams":
        fifo = _fifo(tmp_path / "pipe.yml")
        args = ["train", "--hyperparams", str(fifo), "--runs-dir", str(tmp_path / "runs")]
    elif case == "sweep-spec":
        fifo = _fifo(tmp_path / "spec.yml")
        args = ["sweep", str(tmp_path / "out"), "--spec", str(fifo), "--backend", "process"]
    else:
        fifo = _fifo(tmp_path / "missions" / "manifest.json")
        args = ["plan", "--method", "greedy", "--n", "3", "--count", "1", "--out",
                str(fifo.parent)]  # fmt: skip
    res = _cli(args, tmp_path, timeout=60)
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert res.returncode == 2 and len(lines) == 1, res.stderr[-800:]
    assert fifo.name in lines[0] and "FIFO" in lines[0], lines[0]


_LOADERS = """
import sys
from pathlib import Path
from auv_gym.planning import Mission
from baselines.aggregate.table import read_table_csv
from baselines.training.hyperparams import load_hyperparams
from baselines.evaluation import load_evaluation
root = Path(sys.argv[1])
for name, fn in [("mission", lambda: Mission.from_json(root / "m.json")),
                 ("device", lambda: Mission.from_json("/dev/zero")),
                 ("table", lambda: read_table_csv(root / "t.csv")),
                 ("yaml", lambda: load_hyperparams("paper", root / "h.yml")),
                 ("report", lambda: load_evaluation(root / "report"))]:
    try:
        fn()
        print(name, "accepted")
    except ValueError as exc:
        print(name, "ValueError", exc)
"""


def test_the_loaders_refuse_special_files_with_a_value_error_naming_them(tmp_path: Path) -> None:
    for name in ("m.json", "t.csv", "h.yml", "report/summary.json"):
        _fifo(tmp_path / name)
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    try:
        res = subprocess.run([sys.executable, "-c", _LOADERS, str(tmp_path)], env=env,
                             capture_output=True, text=True, timeout=60)  # fmt: skip
    except subprocess.TimeoutExpired:
        pytest.fail("a loader blocks on a FIFO (or reads /dev/zero forever)")
    lines = dict(ln.split(" ", 1) for ln in res.stdout.splitlines())
    assert set(lines) == {"mission", "device", "table", "yaml", "report"}, res.stderr[-800:]
    for key, culprit, kind in (("mission", "m.json", "FIFO"), ("device", "/dev/zero",
                               "character device"), ("table", "t.csv", "FIFO"),
                               ("yaml", "h.yml", "FIFO"), ("report", "summary.json", "FIFO")):  # fmt: skip
        assert lines[key].startswith("ValueError") and culprit in lines[key], lines[key]
        assert kind in lines[key], lines[key]


# -- 13. OSError kinds: one line naming the path and the reason -------------------------------
def test_a_path_component_too_long_is_one_line_naming_it(tmp_path: Path) -> None:
    long = "x" * 300
    res = _cli([*EVALUATE, "--out", str(tmp_path / long)], tmp_path)
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert res.returncode == 2 and len(lines) == 1, res.stderr[-800:]
    assert "File name too long" in lines[0] and long in lines[0], lines[0]
    res = _cli(["plan", "--method", "greedy", "--n", "3", "--count", "1", "--out",
                str(tmp_path / "m" / long)], tmp_path)  # fmt: skip
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert res.returncode == 2 and len(lines) == 1, res.stderr[-800:]
    assert "File name too long" in lines[0] and "ENAMETOOLONG" in lines[0], lines[0]
    assert not (tmp_path / "m").exists()


def test_a_full_disk_under_demo_is_one_line_naming_the_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import baselines.evaluation.figures as figures

    def disk_full(path: Any, write: Any) -> None:
        raise _os_error(errno.ENOSPC, path)

    monkeypatch.setattr(figures, "write_atomic", disk_full)
    out = tmp_path / "demo.png"
    argv = ["demo", "--agents", "HJB", "--settings", "a", "--max-sa", "0", "--random", "1",
            "--out", str(out)]  # fmt: skip
    assert _status(argv) == 2
    err = capsys.readouterr().err  # after demo's progress bar: one line, no traceback
    line = err.splitlines()[-1]
    assert "Traceback" not in err and line.startswith("auv-gym demo: error: "), err[-800:]
    assert "No space left on device" in line and str(out) in line and "ENOSPC" in line, line


# -- 14. aggregate: the same parser, the same handler, checks before work ---------------------
def _score_table(path: Path) -> Path:
    rows = ["setting,agent,seed,mission,score"]
    rows += [f"b,{a},0,m{m},{v}" for m in range(4) for a, v in (("HJB", 0.0), ("oracle", 1.0))]
    rows += [f"b,PPO,{s},m{m},{0.1 * (s + m)}" for s in range(3) for m in range(4)]
    path.write_text("\n".join(rows) + "\n")
    return path


def test_aggregate_bad_input_is_one_line_exit_2_before_any_work(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import baselines.aggregate.compute as compute
    import baselines.aggregate.report as agg_report

    table = _score_table(tmp_path / "t.csv")
    assert _status(["aggregate", "--bogus"]) == 2
    assert "--bogus" in _one_line(capsys)
    assert _status(["aggregate", "--table", str(table), "--reps", "0"]) == 2
    assert "--reps" in _one_line(capsys)

    def no_bootstrap(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("the bootstrap ran before the arguments were checked")

    monkeypatch.setattr(compute, "aggregate", no_bootstrap)
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    assert _status(["aggregate", "--table", str(table), "--out", str(a_file)]) == 2
    line = _one_line(capsys)
    assert "--out" in line and "a_file" in line, line
    report = tmp_path / "report"
    report.mkdir()
    (report / "summary.json").write_text('{"missions": {"m0": [[0, 0], [1, 1]]}}')
    (report / "scores.csv").write_text("setting,mission,agent,available,score\nb,m0,PPO\n")
    assert _status(["aggregate", str(report), "--out", str(tmp_path / "agg")]) == 2
    line = _one_line(capsys)
    assert "scores.csv line 2" in line and "'available'" in line, line
    monkeypatch.undo()

    def too_big(path: Any, text: str) -> None:
        raise _os_error(errno.EFBIG, path)

    monkeypatch.setattr(agg_report, "write_text_atomic", too_big)
    args = ["aggregate", "--table", str(table), "--out", str(tmp_path / "agg"), "--reps", "20",
            "--profile-reps", "10", "--no-plots"]  # fmt: skip
    assert _status(args) == 2
    line = _one_line(capsys)
    assert "File too large" in line and "aggregate_scores.csv" in line, line


# -- 15. model files ----------------------------------------------------------------------------
def test_an_empty_model_file_and_an_empty_models_folder_are_named(tmp_path: Path) -> None:
    empty = tmp_path / "empty.zip"
    empty.write_bytes(b"")
    with pytest.raises(UsageError, match=r"empty\.zip.*empty \(0 bytes\)"):
        agent_paths(str(empty), None)
    text = tmp_path / "text.zip"
    text.write_text("not an archive")
    with pytest.raises(UsageError, match=r"text\.zip: not a zip archive"):
        agent_paths(str(text), None)
    models = tmp_path / "models"
    models.mkdir()
    with pytest.raises(UsageError, match=rf"no models match in {models}"):
        agent_paths("HJB,PPO-*", str(models))
    with zipfile.ZipFile(models / "ppo_x.zip", "w") as zf:
        zf.writestr("data", "x")
    assert list(agent_paths("HJB,PPO-*", str(models))) == ["HJB", "PPO-x"]


# -- 7 and 8 for training runs: --force keeps the old run until the new one is saved ---------
def _tiny_train(tmp_path: Path) -> list[str]:
    hp = tmp_path / "hp.yml"
    hp.write_text(
        "tiny:\n  env_kwargs: {random_mission_waypoints: 2, v_r: 0.6, dt: 0.05, max_time: 2.0}\n"
        "  n_envs: 2\n  n_timesteps: 128\n  n_steps: 64\n  batch_size: 64\n  n_epochs: 1\n"
        "  policy_kwargs: {net_arch: [8]}\n"
    )
    return ["train", "--preset", "tiny", "--hyperparams", str(hp), "--runs-dir",
            str(tmp_path / "runs"), "--run-name", "r", "--eval-freq", "0", "--checkpoint-freq",
            "0", "--no-progress-bar", "--no-tensorboard"]  # fmt: skip


def test_train_force_keeps_the_old_run_when_saving_fails_and_a_claimed_run_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import baselines.training.run as run
    from auv_gym.files import exclusive_lock

    argv = _tiny_train(tmp_path)
    folder = tmp_path / "runs" / "r"
    (folder / "eval").mkdir(parents=True)
    old = {"args.json": b'{"old": 1}', "model.zip": b"the old model", "eval/evaluations.npz": b"e"}
    for name, data in old.items():
        (folder / name).write_bytes(data)

    def tree() -> dict[str, bytes]:
        return {
            str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()
        }

    with exclusive_lock(folder):  # another command holds the run folder
        assert _status([*argv, "--force"]) == 2
    line = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()][-1]
    assert line.startswith("auv-gym train: error: ") and "in use by another process" in line, line
    assert tree() == old
    real = run.save_checkpoint

    def disk_full(*args: Any, **kwargs: Any) -> None:
        raise _os_error(errno.ENOSPC, folder / "model.zip")

    monkeypatch.setattr(run, "save_checkpoint", disk_full)
    assert _status([*argv, "--force"]) == 2
    line = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()][-1]
    assert "No space left on device" in line and "model.zip" in line, line
    assert tree() == old  # the old run is back, the new run's files are gone
    assert sorted(p.name for p in tmp_path.joinpath("runs").iterdir()) == ["r"]  # no lock left
    monkeypatch.setattr(run, "save_checkpoint", real)
    assert _status([*argv, "--force"]) == 0
    new = tree()
    assert "eval/evaluations.npz" not in new and new["model.zip"] != old["model.zip"]
    assert json.loads(new["args.json"])["args"]["force"] is True


def test_leaderboard_add_a_fifo_is_refused_in_one_line_instead_of_blocking(tmp_path: Path) -> None:
    fifo = _fifo(tmp_path / "r.json")
    args = ["leaderboard", "--add", str(fifo), "--agent", "x", "--entries",
            str(tmp_path / "E"), "--out", str(tmp_path / "lb.md")]  # fmt: skip
    res = _cli(args, tmp_path, timeout=60)
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert res.returncode == 2 and len(lines) == 1, res.stderr[-800:]
    assert "r.json" in lines[0] and "FIFO" in lines[0], lines[0]


def _race(
    argvs: list[list[str]], monkeypatch: pytest.MonkeyPatch, module: Any, name: str
) -> list[int]:
    """Run ``argvs`` in threads that meet at a barrier once each has done ``module.name``
    (the long work, after the --out checks) or has been refused before it."""
    barrier = threading.Barrier(len(argvs), timeout=120)
    done = threading.local()
    real = getattr(module, name)

    def together(*args: Any, **kwargs: Any) -> Any:
        result = real(*args, **kwargs)
        done.flag = True
        barrier.wait()  # every run has checked --out and done its work; now they write
        return result

    monkeypatch.setattr(module, name, together)
    codes: list[int] = [-1] * len(argvs)

    def run(i: int) -> None:
        codes[i] = _status(argvs[i])
        if not getattr(done, "flag", False):
            barrier.wait()  # refused before the work: let the others go on

    threads = [threading.Thread(target=run, args=(i,)) for i in range(len(argvs))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    return codes


def _error_line(capsys: pytest.CaptureFixture[str]) -> str:
    lines = [ln for ln in capsys.readouterr().err.splitlines() if "error:" in ln]
    assert len(lines) == 1, lines
    return lines[0]


def test_two_concurrent_scores_into_one_out_file_one_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import baselines.cli.score as cli_score

    out = tmp_path / "r.json"
    base = ["score", "heading-law", "--tier", "calm", "--out", str(out)]
    runs = [[*base, "--episodes", str(n)] for n in (1, 2)]
    codes = _race(runs, monkeypatch, cli_score, "score_tiers")
    assert sorted(codes) == [0, 2], codes
    line = _error_line(capsys)
    assert "r.json" in line and ("another auv-gym command" in line or "--force" in line), line
    assert json.loads(out.read_text())["command"].endswith(f"--episodes {codes.index(0) + 1}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.json"]  # no lock file left


def test_demo_out_is_not_replaced_without_force_nor_by_a_concurrent_demo(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import baselines.evaluation as bev

    monkeypatch.setenv("MPLCONFIGDIR", str(tmp_path / "mpl"))
    out = tmp_path / "figs" / "d.png"
    demo = ["demo", "--random", "1", "--agents", "heading-law", "--out", str(out)]
    codes = _race([[*demo, "--seed", str(s)] for s in (0, 1)], monkeypatch, bev, "evaluate")
    assert sorted(codes) == [0, 2], codes
    line = _error_line(capsys)
    assert "d.png" in line and ("another auv-gym command" in line or "--force" in line), line
    assert sorted(p.name for p in out.parent.iterdir()) == ["d.png"]  # no lock file left
    monkeypatch.undo()
    monkeypatch.setenv("MPLCONFIGDIR", str(tmp_path / "mpl"))
    out.write_bytes(b"the user's own figure")
    assert _status(demo) == 2
    line = _error_line(capsys)
    assert "--out" in line and "d.png" in line and "--force" in line, line
    assert out.read_bytes() == b"the user's own figure"
    assert _status([*demo, "--force"]) == 0
    assert out.read_bytes().startswith(b"\x89PNG")
