"""``auv-gym``: every user error is one line on stderr with exit status 2, no traceback;
nothing shipped or saved is overwritten without an explicit flag."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import zipfile
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import pytest

import baselines
from baselines import cli

REPO = Path(__file__).resolve().parents[1]
SHIPPED_MISSIONS = Path(baselines.__file__).with_name("missions")


def _run(
    args: list[str], cwd: Path, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    full = {**os.environ, "PYTHONPATH": str(REPO), **(env or {})}
    full.pop("AUV_GYM_DEBUG", None)
    return subprocess.run(
        [sys.executable, "-m", "baselines.cli", *args], cwd=cwd, env=full, capture_output=True,
        text=True, timeout=120,
    )  # fmt: skip


def _tree_digest(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir())}


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Bad inputs on disk: a plain file, an empty folder, a broken YAML, a damaged model..."""
    root = tmp_path_factory.mktemp("cli")
    out: dict[str, Path] = {"root": root}
    out["file"] = root / "a_file.txt"
    out["file"].write_text("not a folder")
    out["empty"] = root / "empty"
    out["empty"].mkdir()
    out["yaml"] = root / "bad.yml"
    out["yaml"].write_text("paper: {env_kwargs: [unclosed\n")
    out["zip"] = root / "broken.zip"
    out["zip"].write_bytes(b"PK\x03\x04 this is not a zip archive")
    ckpt = root / "ckpt"
    ckpt.mkdir()
    (ckpt / "model.zip").write_bytes(b"unused: the statistics are read first")
    (ckpt / "vecnormalize.pkl").write_bytes(b"\x80\x04\x95garbage")
    out["ckpt"] = ckpt / "model.zip"
    run = root / "runs" / "taken"
    run.mkdir(parents=True)
    (run / "args.json").write_text("{}")
    (run / "model.zip").write_bytes(b"old model")
    out["runs"] = root / "runs"
    mission = root / "missions" / "sa_greedy_s0.json"
    mission.parent.mkdir()
    mission.write_text('{"keep": "me"}')
    out["missions"] = mission.parent
    report = root / "report"
    report.mkdir()
    (report / "summary.json").write_text('{"agents": 3}')
    (report / "episodes.csv").write_text("agent,setting\nHJB\n")
    (report / "trajectories.npz").write_bytes(b"PK\x03\x04 damaged")
    out["report"] = report
    out["badman"] = root / "badman"
    out["badman"].mkdir()
    (out["badman"] / "manifest.json").write_text("{ damaged")
    out["listspec"] = root / "list_kwargs.yml"
    out["listspec"].write_text(
        "tasks:\n  - {key: a, fn: 'baselines.sweep.tasks:flaky', kwargs: [1]}\n"
    )
    good = root / "good_report"
    _tiny_report(good)
    for name, damage in REPORT_DAMAGE.items():
        shutil.copytree(good, root / name)
        damage(root / name)
        out[name] = root / name
    return out


class _Pursuit:
    """Turn towards the target (acts on the 'paper' observation)."""

    def predict(self, obs: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[Any, Any]:  # fmt: skip
        import numpy as np

        return np.clip(3.0 * obs[:, 1:2], -1, 1).astype(np.float32), state


def _tiny_report(out: Path) -> None:
    """A real report of ``auv-gym evaluate``'s writer: one agent, one short mission."""
    import numpy as np

    from baselines.evaluation import FIG6_SETTINGS, Agent, evaluate, write_report

    agents = {"pursuit": Agent.fixed("pursuit", _Pursuit(), "paper")}
    missions = {"hop": np.array([[1.0, 1.0], [1.3, 1.2]])}
    ev = evaluate(agents, missions, FIG6_SETTINGS[:1], 2, seed=0, progress=False)
    write_report(ev, out, figures=False, echo=False)


def _rewrite_npz(path: Path, members: dict[str, bytes]) -> None:
    with zipfile.ZipFile(path) as zf:
        data = {i.filename: zf.read(i) for i in zf.infolist()}
    data.pop("index_json.npy")
    data.update(members)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for k, v in data.items():
            zf.writestr(k, v)


def _flip_deflate(path: Path) -> None:
    """Corrupt the compressed bytes of the largest member (its CRC and sizes kept)."""
    raw = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as zf:
        info = max(zf.infolist(), key=lambda i: i.compress_size)
    start = info.header_offset + 30 + len(info.filename.encode()) + len(info.extra)
    for k in range(start + 2, start + min(info.compress_size, 40)):
        raw[k] ^= 0x5A
    path.write_bytes(bytes(raw))


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


#: Damage to a valid report folder; each must be refused naming the damaged file.
REPORT_DAMAGE: dict[str, Callable[[Path], None]] = {
    "tracks_truncated": lambda d: _truncate(d / "trajectories.npz"),
    "tracks_bad_deflate": lambda d: _flip_deflate(d / "trajectories.npz"),
    "tracks_index_not_npy": lambda d: _rewrite_npz(d / "trajectories.npz", {"index_json": b"x"}),
    "summary_no_agents": lambda d: (d / "summary.json").write_text('{"settings": []}'),
    "episodes_empty": lambda d: (d / "episodes.csv").write_text(
        (d / "episodes.csv").read_text().splitlines()[0] + "\n"
    ),
}


# (arguments, a fragment the one-line message must contain). "{name}" is a path in `files`.
BAD: list[tuple[str, str]] = [
    ("", "required"),
    ("evaluate --episodes 0", "--episodes"),
    ("evaluate --seed -1", "--seed"),
    ("evaluate --full --dt 0", "--dt"),
    ("evaluate --full --dt 100", "dt"),
    ("evaluate --full --max-sa -1", "--max-sa"),
    ("evaluate --full --random -1", "--random"),
    ("evaluate --torch-threads 0", "--torch-threads"),
    ("evaluate --settings ''", "--settings"),
    ("evaluate --settings a,z", "'z'"),
    ("evaluate --agents ''", "--agents"),
    ("evaluate --agents /nonexistent.zip", "no model file at /nonexistent.zip"),
    ("evaluate --full --agents {zip} --max-sa 0 --random 1", "cannot load"),
    ("evaluate --agents PPO-paper --models-dir {empty}", "no model file"),
    ("evaluate --full --missions-dir /nonexistent", "--missions-dir"),
    ("evaluate --full --missions-dir {empty}", "no mission"),
    ("evaluate --full --max-sa 0 --random 0", "no missions"),
    ("evaluate --out {file}", "not a folder"),
    ("evaluate --bogus 1", "unrecognized"),
    ("evaluate --agents robot", "is not one of"),
    ("evaluate --full --oracle-legs 0", "--oracle-legs"),
    ("evaluate --full --oracle-h 0", "--oracle-h"),
    ("evaluate --full --settings a --agents HJB,oracle", "none of them is in --settings"),
    ("evaluate --full --oracle-settings z", "--oracle-settings: unknown setting 'z'"),
    ("evaluate --full --oracle-cache-dir {file}", "not a folder"),
    ("sweep", "required"),
    ("sweep {root}/sweep --workers 0 --backend process", "workers"),
    ("sweep {root}/sweep --spec {listspec} --backend process", "tasks[0] ('a'): kwargs"),
    ("aggregate", "report"),
    ("aggregate {root}/no-such-report --out {root}/agg", "no-such-report"),
    ("evaluate --out " + str(SHIPPED_MISSIONS), "inside the installed package"),
    ("demo --out " + str(SHIPPED_MISSIONS / "x.png"), "inside the installed package"),
    ("train --runs-dir " + str(SHIPPED_MISSIONS.parent / "runs"), "inside the installed package"),
    ("plan --count -2", "--count"),
    ("plan --method bogus", "invalid choice"),
    ("plan --d-r -0.3", "--d-r"),
    ("plan --out {file}", "not a folder"),
    ("plan --out " + str(SHIPPED_MISSIONS), "--force"),
    ("plan --method greedy --out {missions}", "sa_greedy_s0.json"),
    ("plan --method greedy --out {badman}", "manifest.json is not a manifest"),
    ("plan --n 1 --method greedy --out {empty}", "n"),
    ("solve --method foo", "invalid choice"),
    ("solve --sigma 0", "--sigma"),
    ("solve --sigma 1e9", "sigma"),
    ("solve --n-phi 7", "n_phi"),
    ("figures /nonexistent/report", "no report"),
    ("figures {report}", "not a readable report"),
    ("figures {tracks_truncated}", "trajectories.npz is not a valid trajectories file"),
    ("figures {tracks_bad_deflate}", "trajectories.npz is not a valid trajectories file"),
    ("figures {tracks_index_not_npy}", "trajectories.npz is not a valid trajectories file"),
    ("figures {summary_no_agents}", "summary.json is not a valid report file"),
    ("figures {episodes_empty}", "no episodes in {episodes_empty}/episodes.csv"),
    ("demo --out {file}", ".png"),
    ("demo --out {file}/x.png", "not a folder"),
    ("demo --mission nope --agents HJB", "nope"),
    ("demo --episodes 3", "unrecognized"),
    ("train --seed -1", "--seed"),
    ("train --eval-envs 0", "--eval-envs"),
    ("train --runs-dir {file}", "--runs-dir"),
    ("train --ship --ship-best --eval-freq 0", "eval_freq"),
    ("train --hyperparams {yaml}", "bad.yml"),
    ("train --resume {ckpt} --run-name fresh --runs-dir {runs}", "vecnormalize.pkl"),
    ("train --runs-dir {runs} --run-name taken", "--force"),
    ("train --ship --models-dir {file} --runs-dir {runs} --run-name shipped", "--models-dir"),
]


#: Cases also run in a real subprocess (the interpreter's own exit path, import-time warnings,
#: torch in a fresh process); the in-process run of every case is the same check, 10x faster.
IN_A_SUBPROCESS = ("", "evaluate --episodes 0", "train --seed -1", "plan --method bogus",
                   "sweep {root}/sweep --workers 0 --backend process")  # fmt: skip


def _one_line_exit_2(rc: int, stderr: str, frag: str) -> bool:
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    return (rc == 2 and len(lines) == 1 and "Traceback" not in stderr
            and lines[0].startswith("auv-gym") and frag in lines[0])  # fmt: skip


def test_every_user_error_is_one_line_and_exit_2(files: dict[str, Path]) -> None:
    """Each bad command line through ``baselines.cli.main`` in this process (its own working
    folder, a fresh process's warning filters), a few also in a subprocess: exit 2, one
    stderr line naming the problem."""
    import shlex

    from catalogue.runner import call_main, isolated

    fmt = {k: str(v) for k, v in files.items()}
    cwd = files["root"] / "cwd"
    cwd.mkdir(exist_ok=True)
    failures = []
    for a, frag in BAD:
        args, frag = shlex.split(a.format(**fmt)), frag.format(**fmt)
        with isolated(cwd, {"AUV_GYM_DEBUG": None}):
            rc, err = call_main(args)
        if not _one_line_exit_2(rc, err, frag):
            failures.append(f"{args}: rc={rc} stderr={err[-600:]!r}")
    sub = [(shlex.split(a.format(**fmt)), f.format(**fmt)) for a, f in BAD if a in IN_A_SUBPROCESS]
    assert len(sub) == len(IN_A_SUBPROCESS)
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(lambda c: _run(c[0], cwd), sub))
    for (args, frag), res in zip(sub, results, strict=True):
        if not _one_line_exit_2(res.returncode, res.stderr, frag):
            failures.append(f"subprocess {args}: rc={res.returncode} stderr={res.stderr[-600:]!r}")
    assert not failures, "\n".join(failures)
    # Nothing was written by the refused commands.
    assert json.loads((files["missions"] / "sa_greedy_s0.json").read_text()) == {"keep": "me"}
    assert (files["runs"] / "taken" / "model.zip").read_bytes() == b"old model"
    assert sorted(p.name for p in (files["runs"]).iterdir()) == ["taken"]
    assert not any(files["empty"].iterdir())
    assert not (cwd / "runs").exists() and not (cwd / "reports").exists()
    assert [p.name for p in files["badman"].iterdir()] == ["manifest.json"]
    assert not (files["root"] / "sweep").exists()  # arguments checked before the folder
    for name in REPORT_DAMAGE:  # no figure drawn from a damaged or empty report
        assert not list(files[name].glob("*.png")), name


def test_version_prints_the_package_version(tmp_path: Path) -> None:
    import auv_gym

    res = _run(["--version"], tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == f"auv-gym {auv_gym.__version__}"


def test_a_damaged_report_is_one_value_error_naming_the_file(files: dict[str, Path]) -> None:
    from baselines.evaluation import load_evaluation

    culprit = {"tracks": "trajectories.npz", "summary": "summary.json"}
    for name in REPORT_DAMAGE:
        if name.startswith("episodes"):
            continue
        with pytest.raises(ValueError, match=culprit[name.split("_")[0]]) as exc:
            load_evaluation(files[name])
        assert str(files[name]) in str(exc.value), name
    assert len(load_evaluation(files["root"] / "good_report").episodes) == 2


def test_plan_with_default_output_leaves_the_shipped_missions_alone(tmp_path: Path) -> None:
    before = _tree_digest(SHIPPED_MISSIONS)
    res = _run(["plan", "--count", "1"], tmp_path)
    assert res.returncode == 0, res.stderr
    assert _tree_digest(SHIPPED_MISSIONS) == before
    made = tmp_path / cli.DEFAULT_PLAN_DIR
    assert sorted(p.name for p in made.iterdir()) == ["manifest.json", "sa_paper_s0.json"]
    # The same mission as the shipped one of seed 0 (same planner, same seed).
    new = json.loads((made / "sa_paper_s0.json").read_text())
    old = json.loads((SHIPPED_MISSIONS / "sa_paper_s0.json").read_text())
    assert new["waypoints"] == old["waypoints"]


def test_plan_refuses_to_replace_a_mission_without_force_and_merges_the_manifest(
    tmp_path: Path,
) -> None:
    def plan(*extra: str) -> int:
        args = ["plan", "--method", "greedy", "--count", "1", "--out", str(tmp_path), *extra]
        with pytest.raises(SystemExit) as exc:
            cli.main(args)
            raise SystemExit(0)
        return int(exc.value.code or 0)

    def waypoints() -> Any:
        return json.loads((tmp_path / "sa_greedy_s0.json").read_text())["waypoints"]

    assert plan("--seed", "0") == 0
    first, raw = waypoints(), (tmp_path / "sa_greedy_s0.json").read_bytes()
    assert plan("--seed", "0", "--count", "2") == 2  # s0 exists: nothing planned at all
    assert not (tmp_path / "sa_greedy_s1.json").exists()
    assert (tmp_path / "sa_greedy_s0.json").read_bytes() == raw
    assert plan("--seed", "1", "--v-r", "2.5") == 0  # a new name: fine, manifest merged
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    entries = {m["name"]: m for m in manifest["missions"]}
    assert sorted(entries) == ["sa_greedy_s0", "sa_greedy_s1"]
    assert entries["sa_greedy_s0"]["v_r"] == 2.0 and manifest["v_r"] == 2.5
    assert waypoints() == first
    (tmp_path / "sa_greedy_s0.json").write_text("{}")
    assert plan("--seed", "0", "--force") == 0
    assert waypoints() == first
    names = [m["name"] for m in json.loads((tmp_path / "manifest.json").read_text())["missions"]]
    assert sorted(names) == ["sa_greedy_s0", "sa_greedy_s1"]


def test_solve_says_cached_only_when_the_file_was_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    grid = ["--n-r", "10", "--n-phi", "8", "--n-controls", "5"]
    blocker = tmp_path / "blocker"
    blocker.write_text("a file where the cache folder should be")
    monkeypatch.setenv("AUV_GYM_CACHE", str(blocker))
    cli.main(["solve", *grid])
    out = capsys.readouterr()
    assert "NOT cached" in out.out and "cached at" not in out.out
    assert "could not cache" in out.err
    monkeypatch.setenv("AUV_GYM_CACHE", str(tmp_path / "cache"))
    cli.main(["solve", *grid])
    out = capsys.readouterr()
    assert "cached at" in out.out
    files = list((tmp_path / "cache" / "hjb").glob("*.npz"))
    assert len(files) == 1 and str(files[0]) in out.out


def _raiser(exc: BaseException) -> Callable[[Any], None]:
    def run(_args: Any) -> None:
        raise exc

    return run


@pytest.mark.parametrize(
    "exc", [ValueError("bad\nvalue"), FileNotFoundError("gone"), cli.UsageError("usage")]
)
def test_user_errors_become_one_line_exit_2(
    exc: Exception, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.delenv("AUV_GYM_DEBUG", raising=False)
    monkeypatch.setattr(cli, "cmd_solve", _raiser(exc))
    with pytest.raises(SystemExit) as info:
        cli.main(["solve"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("auv-gym solve: error: ")
    assert " ".join(str(exc).split()) in err
    # With AUV_GYM_DEBUG the exception itself propagates (its traceback is shown).
    monkeypatch.setenv("AUV_GYM_DEBUG", "1")
    with pytest.raises(type(exc)):
        cli.main(["solve"])


@pytest.mark.parametrize("exc", [RuntimeError("bug"), KeyError("bug"), TypeError("bug")])
def test_bugs_keep_their_traceback(exc: Exception, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("AUV_GYM_DEBUG", raising=False)
    monkeypatch.setattr(cli, "cmd_solve", _raiser(exc))
    with pytest.raises(type(exc)):
        cli.main(["solve"])


@pytest.mark.parametrize(
    ("kind", "good", "bad"),
    [
        (cli.positive_int, {"1": 1, "12": 12}, ["0", "-1", "1.5", "x", ""]),
        (cli.nonneg_int, {"0": 0, "7": 7}, ["-1", "2.0", "nan"]),
        (cli.positive_float, {"0.5": 0.5, "1e-3": 1e-3}, ["0", "-1", "nan", "inf", "x"]),
        (cli.nonneg_float, {"0": 0.0, "2": 2.0}, ["-1e-9", "nan", "-inf"]),
    ],
)
def test_argument_types(kind: Any, good: dict[str, float], bad: list[str]) -> None:
    import argparse

    for text, value in good.items():
        assert kind(text) == value and type(kind(text)) is type(value)
    for text in bad:
        with pytest.raises(argparse.ArgumentTypeError, match="must be"):
            kind(text)


def test_train_parser_defaults_are_the_train_args_defaults() -> None:
    import dataclasses

    from baselines.training import TrainArgs

    args = cli.build_parser().parse_args(["train"])
    names = {f.name for f in dataclasses.fields(TrainArgs)}
    parsed = {k: v for k, v in vars(args).items() if k in names}
    assert set(parsed) == names
    assert TrainArgs(**parsed) == TrainArgs()


def test_the_train_options_are_generated_from_the_train_args_fields(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A field added to TrainArgs is an option at once, typed and ranged by its metadata."""
    import dataclasses

    from baselines.training import args as targs

    @dataclasses.dataclass(frozen=True)
    class Wider(targs.TrainArgs):
        n_widgets: int = targs._arg(3, "widgets per run", min=1)
        dry_run: bool = targs._arg(False, "plan only", negatable=False)

    monkeypatch.setattr(cli, "TrainArgs", Wider)
    parser = cli.build_parser()
    got = parser.parse_args(["train", "--n-widgets", "5", "--dry-run", "--no-tensorboard"])
    assert (got.n_widgets, got.dry_run, got.tensorboard) == (5, True, False)
    assert parser.parse_args(["train"]).n_widgets == 3
    with pytest.raises(SystemExit) as exc:
        parser.parse_args(["train", "--n-widgets", "0"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--n-widgets" in err[0] and ">= 1" in err[0]
    with pytest.raises(SystemExit):
        parser.parse_args(["train", "--no-dry-run"])  # a plain flag has no negation
    with pytest.raises(SystemExit):
        parser.parse_args(["train", "--algo", "a2c"])  # choices from the field


def test_train_args_range_checks_come_from_the_field_metadata() -> None:
    from baselines.training import TrainArgs

    with pytest.raises(ValueError, match="eval_envs"):
        TrainArgs(eval_envs=4097)
    with pytest.raises(ValueError, match="n_eval_episodes"):
        TrainArgs(n_eval_episodes=0)
    assert TrainArgs(eval_envs=4096, checkpoint_freq=0).eval_envs == 4096


def test_demo_draws_one_episode_per_agent(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "demo" / "d.png"
    cli.main(["demo", "--agents", "HJB", "--settings", "a", "--max-sa", "0", "--random", "1",
              "--out", str(out)])  # fmt: skip
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    lines = [ln for ln in capsys.readouterr().out.splitlines() if "HJB:" in ln]
    assert len(lines) == 1 and "a_no_current" in lines[0] and "reached 14/14" in lines[0]
