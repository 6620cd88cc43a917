"""The sweep engine: backends agree, a killed sweep resumes, failures are retried and reported.

The task is a short seeded rollout of the env (:func:`baselines.sweep.tasks.rollout`), whose
result each test recomputes in this process as the reference.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from baselines.cli import exit_status
from baselines.sweep import (
    FAILURES,
    Task,
    grid_tasks,
    load_result,
    ray_available,
    run_sweep,
    tasks_from_spec,
)
from baselines.sweep.spec import load_spec
from baselines.sweep.tasks import flaky, rollout, train_run

ROLLOUT = "baselines.sweep.tasks:rollout"
FLAKY = "baselines.sweep.tasks:flaky"
ROOT = Path(__file__).resolve().parent.parent

needs_ray = pytest.mark.skipif(
    not ray_available() and not os.environ.get("CI"),
    reason="ray is not installed (pip install 'auv_gym[ray]'); CI runs this test",
)


def rollouts(seeds: list[int], n_steps: int = 600) -> list[Task]:
    return grid_tasks(ROLLOUT, {"seed": seeds}, "roll-s{seed}", {"n_steps": n_steps})


def results(out: Path, tasks: list[Task]) -> dict[str, object]:
    return {t.key: load_result(out, t.key) for t in tasks}


def test_task_and_spec_validation() -> None:
    with pytest.raises(ValueError, match="key"):
        Task("../evil", ROLLOUT)
    with pytest.raises(ValueError, match="key"):
        Task(".hidden", ROLLOUT)
    with pytest.raises(ValueError, match="fn"):
        Task("a", "no_colon")
    with pytest.raises(TypeError, match="JSON"):
        Task("a", ROLLOUT, {"seed": object()})
    with pytest.raises(ValueError, match="unknown fields"):
        tasks_from_spec({"tasks": [], "grdi": {}})
    with pytest.raises(ValueError, match="not in the grid"):
        grid_tasks(ROLLOUT, {"seed": [0]}, "r-{sed}")
    tasks = tasks_from_spec(
        {"fn": ROLLOUT, "grid": {"seed": [0, 1], "gain": [1.0, 2.0]}, "key": "g{gain}-s{seed}",
         "kwargs": {"n_steps": 5}, "tasks": [{"key": "x", "fn": ROLLOUT, "kwargs": {"seed": 9}}]}
    )  # fmt: skip
    assert [t.key for t in tasks] == ["x", "g1.0-s0", "g2.0-s0", "g1.0-s1", "g2.0-s1"]
    assert tasks[2].kwargs == {"n_steps": 5, "seed": 0, "gain": 2.0}
    with pytest.raises(ValueError, match="unique"):
        run_sweep([Task("a", ROLLOUT), Task("a", ROLLOUT)], "unused", log=None)
    with pytest.raises(ValueError, match="reserved"):
        run_sweep([Task("failures", ROLLOUT)], "unused", log=None)
    with pytest.raises(ValueError, match="retries"):
        run_sweep([Task("a", ROLLOUT)], "unused", retries=-1, log=None)
    for bad in ({"tasks": [{"key": "t", "fn": ROLLOUT, "kwargs": [1, 2]}]},
                {"fn": ROLLOUT, "grid": {"seed": [0]}, "key": "s{seed}", "kwargs": [1]},
                {"fn": ROLLOUT, "grid": {"seed": 3}, "key": "s{seed}"},
                {"fn": ROLLOUT, "grid": [["seed", 3]], "key": "s{seed}"}):  # fmt: skip
        with pytest.raises(ValueError, match="tasks\\[0\\] \\('t'\\): kwargs|kwargs|grid"):
            tasks_from_spec(bad)


def test_bad_arguments_leave_no_folder_behind(tmp_path: Path) -> None:
    """Every argument is checked before the output folder (and its lock) is created."""
    out = tmp_path / "out"
    tasks = [Task("a", ROLLOUT, {"seed": 0})]
    for bad in ({"workers": 0}, {"workers": 1.5}, {"backend": "slurm"}, {"cpus_per_task": 0},
                {"backend": "process", "address": "auto"}, {"retries": -1}):  # fmt: skip
        with pytest.raises(ValueError):
            run_sweep(tasks, out, log=None, **{"backend": "process", **bad})
        assert not out.exists(), bad
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    with pytest.raises(ValueError, match="out .*a_file.*not a folder"):
        run_sweep(tasks, blocker / "sub", backend="process", workers=1, log=None)


def test_a_spec_with_list_kwargs_names_the_file_and_the_task(tmp_path: Path) -> None:
    spec = tmp_path / "sweep.yml"
    spec.write_text(f"tasks:\n  - {{key: first, fn: '{ROLLOUT}', kwargs: [1, 2]}}\n")
    with pytest.raises(
        ValueError, match="sweep.yml.*tasks\\[0\\] \\('first'\\): kwargs must be a mapping"
    ):
        load_spec(spec)
    spec.write_text("tasks: [unclosed\n")
    with pytest.raises(ValueError, match="sweep.yml"):
        load_spec(spec)
    assert exit_status(["sweep", str(tmp_path / "out"), "--spec", str(spec)]) == 2
    assert not (tmp_path / "out").exists()


def test_process_pool_results_are_the_tasks_results(tmp_path: Path) -> None:
    tasks = rollouts([0, 1, 2])
    report = run_sweep(tasks, tmp_path, backend="process", workers=2, log=None)
    assert sorted(report.computed) == sorted(t.key for t in tasks) and report.ok
    got = results(tmp_path, tasks)
    for t in tasks:
        assert got[t.key] == rollout(**t.kwargs)  # the same function, run here
    # The seeds matter: equal results would not tell a right backend from a wrong one.
    assert len({json.dumps(v) for v in got.values()}) == 3
    assert json.loads((tmp_path / FAILURES).read_text()) == []
    again = run_sweep(tasks, tmp_path, backend="process", workers=2, log=None)
    assert again.computed == [] and sorted(again.skipped) == sorted(report.computed)


@needs_ray
def test_ray_and_process_pool_give_identical_results(tmp_path: Path) -> None:
    tasks = rollouts([3, 4, 5, 6])
    run_sweep(tasks, tmp_path / "pool", backend="process", workers=2, log=None)
    report = run_sweep(tasks, tmp_path / "ray", backend="ray", workers=2, log=None)
    assert report.backend.startswith("ray") and report.ok
    assert results(tmp_path / "ray", tasks) == results(tmp_path / "pool", tasks)


def test_a_changed_task_under_a_finished_key_needs_overwrite(tmp_path: Path) -> None:
    run_sweep(rollouts([0], n_steps=50), tmp_path, backend="process", workers=1, log=None)
    changed = rollouts([0], n_steps=60)
    with pytest.raises(ValueError, match="overwrite"):
        run_sweep(changed, tmp_path, backend="process", workers=1, log=None)
    report = run_sweep(changed, tmp_path, backend="process", workers=1, overwrite=True, log=None)
    assert report.computed == ["roll-s0"]
    assert load_result(tmp_path, "roll-s0") == rollout(0, n_steps=60)


def test_failing_tasks_are_retried_and_reported_without_losing_the_others(tmp_path: Path) -> None:
    state = str(tmp_path / "state")
    tasks = [
        Task("once", FLAKY, {"state_dir": state, "key": "once", "fail_times": 1, "value": 7}),
        Task("always", FLAKY, {"state_dir": state, "key": "always", "fail_times": 5}),
        *rollouts([0], n_steps=50),
    ]
    out = tmp_path / "out"
    report = run_sweep(tasks, out, backend="process", workers=2, retries=2, log=None)
    assert report.failed == ["always"] and not report.ok
    assert sorted(report.computed) == ["once", "roll-s0"]
    once = json.loads((out / "once.json").read_text())
    assert once["result"] == 7 and once["attempts"] == 2
    failures = json.loads((out / FAILURES).read_text())
    assert [f["key"] for f in failures] == ["always"] and failures[0]["attempts"] == 3
    assert "planned failure 3 of 5" in failures[0]["error"]
    assert (Path(state) / "always.calls").read_text() == "xxx"  # 1 + 2 retries, no more
    assert not (out / "always.json").exists()
    # A rerun retries only the failed task: calls 4 and 5 fail, the 6th succeeds.
    again = run_sweep(tasks, out, backend="process", workers=2, retries=2, log=None)
    assert again.computed == ["always"] and sorted(again.skipped) == ["once", "roll-s0"]
    assert json.loads((out / FAILURES).read_text()) == []
    assert (Path(state) / "once.calls").read_text() == "xx"


def test_a_dead_worker_is_charged_to_its_task_only(tmp_path: Path) -> None:
    # The dying task breaks the pool and the attempts beside it; with no retries allowed,
    # those must still finish (rerun alone), and only the culprit be reported.
    tasks = [Task("dies", "os:_exit", {"status": 3}), *rollouts([1, 2], n_steps=4000)]
    report = run_sweep(tasks, tmp_path, backend="process", workers=2, retries=0, log=None)
    assert report.failed == ["dies"] and sorted(report.computed) == ["roll-s1", "roll-s2"]
    assert load_result(tmp_path, "roll-s1") == rollout(1, n_steps=4000)
    failures = json.loads((tmp_path / FAILURES).read_text())
    assert failures[0]["attempts"] == 1 and "worker process died" in failures[0]["error"]
    retried = run_sweep(
        tasks[:1], tmp_path / "again", backend="process", workers=1, retries=1, log=None
    )
    assert retried.failed == ["dies"] and retried.retried == ["dies"]


def start_sweep(tasks: list[Task], out: Path, workers: int) -> subprocess.Popen[bytes]:
    """``python -m baselines.cli sweep out`` on the process pool in a subprocess, the leader of
    a new session (process group) holding the driver and its workers."""
    spec = out.parent / "spec.json"
    spec.write_text(json.dumps({"tasks": [t.spec() for t in tasks]}))
    return subprocess.Popen(
        [sys.executable, "-m", "baselines.cli", "sweep", str(out), "--spec", str(spec),
         "--backend", "process", "--workers", str(workers)],
        cwd=ROOT, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip


def test_a_killed_sweep_resumes_without_recomputing(tmp_path: Path) -> None:
    tasks = rollouts(list(range(16)), n_steps=4000)
    out = tmp_path / "out"
    proc = start_sweep(tasks, out, workers=1)
    deadline = time.monotonic() + 120
    while len(list(out.glob("roll-*.json"))) < 3 and time.monotonic() < deadline:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)  # the driver and its pool worker
    proc.wait()
    # A write interrupted by the kill leaves only a temporary file, never a partial result.
    (out / ".roll-s15.json.host-999999.abcdefgh.tmp").write_text('{"key": "roll-s15", "res')
    finished = sorted(p.stem for p in out.glob("roll-*.json"))
    assert 3 <= len(finished) < len(tasks), "the kill must land midway"
    stamps = {k: (out / f"{k}.json").stat() for k in finished}
    for k in finished:  # complete files with the right results
        assert load_result(out, k) == rollout(int(k.removeprefix("roll-s")), n_steps=4000)

    report = run_sweep(tasks, out, backend="process", workers=2, log=None)
    assert sorted(report.skipped) == finished
    assert sorted(report.computed) == sorted(set(t.key for t in tasks) - set(finished))
    for k in finished:  # not rewritten
        st = (out / f"{k}.json").stat()
        assert (st.st_ino, st.st_mtime_ns) == (stamps[k].st_ino, stamps[k].st_mtime_ns)
    assert list(out.glob(".*.tmp")) == []
    assert load_result(out, "roll-s15") == rollout(15, n_steps=4000)


def _stat(pid: int) -> list[str] | None:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None


def _alive(pid: int) -> bool:
    fields = _stat(pid)
    return fields is not None and fields[0] != "Z"  # a zombie is dead


def _children(pid: int) -> list[int]:
    found = [(int(d.name), _stat(int(d.name))) for d in Path("/proc").iterdir() if d.name.isdigit()]
    return [p for p, f in found if f is not None and int(f[1]) == pid and f[0] != "Z"]


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def test_sigterm_to_the_driver_stops_its_workers_too(tmp_path: Path) -> None:
    """SIGTERM to the driver alone (as ``kill PID`` or a job scheduler sends it): the
    driver exits 143 and takes its pool workers with it; before, they ran on as orphans,
    writing into run folders a resumed sweep would also write into."""
    tasks = rollouts(list(range(16)), n_steps=4000)
    out = tmp_path / "out"
    proc = start_sweep(tasks, out, workers=2)
    try:
        deadline = time.monotonic() + 120
        while len(list(out.glob("roll-*.json"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.02)
        assert list(out.glob("roll-*.json")), "the sweep never got going"
        workers = _children(proc.pid)  # each leads its own process group
        assert workers, "no pool worker found"
        proc.send_signal(signal.SIGTERM)  # the driver only, not its process group
        assert proc.wait(timeout=60) == 143
        deadline = time.monotonic() + 20
        while (_group_alive(proc.pid) or any(map(_alive, workers))) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _group_alive(proc.pid), "a process of the driver's group outlived it"
        assert not any(map(_alive, workers)), "a pool worker outlived the driver"
    finally:
        if _group_alive(proc.pid):
            os.killpg(proc.pid, signal.SIGKILL)
    finished = sorted(p.stem for p in out.glob("roll-*.json"))
    assert len(finished) < len(tasks)
    for k in finished:  # complete files with the right results
        assert load_result(out, k) == rollout(int(k.removeprefix("roll-s")), n_steps=4000)
    report = run_sweep(tasks, out, backend="process", workers=2, log=None)
    assert sorted(report.skipped) == finished and not report.failed


def test_cli_bad_input_is_one_line_and_status_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert exit_status(["sweep", str(tmp_path), "--spec", str(tmp_path / "missing.yml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "spec must be an existing" in err[0]
    assert exit_status(["sweep", str(tmp_path), "--backend", "process", "--address", "auto"]) == 2
    assert "address" in capsys.readouterr().err


def test_cli_runs_a_spec_and_reports_failures(tmp_path: Path) -> None:
    spec = tmp_path / "s.yml"
    spec.write_text(
        f"fn: {ROLLOUT}\ngrid: {{seed: [0, 1]}}\nkey: r{{seed}}\nkwargs: {{n_steps: 30}}\n"
        f"tasks: [{{key: bad, fn: {ROLLOUT}, kwargs: {{seed: 0, env_kwargs: {{sigma: -1}}}}}}]\n"
    )
    out = tmp_path / "out"
    argv = [str(out), "--spec", str(spec), "--backend", "process", "--workers", "1", "--quiet"]
    assert exit_status(["sweep", *argv, "--retries", "0"]) == 1
    assert load_result(out, "r1") == rollout(1, n_steps=30)
    (failure,) = json.loads((out / FAILURES).read_text())
    assert failure["key"] == "bad" and "sigma" in failure["error"]


def test_flaky_counts_calls(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError, match="1 of 2"):
        flaky(str(tmp_path), "k", 2)
    with pytest.raises(RuntimeError, match="2 of 2"):
        flaky(str(tmp_path), "k", 2)
    assert flaky(str(tmp_path), "k", 2, value=[1]) == [1]


def test_train_run_rejects_unknown_options() -> None:
    with pytest.raises(ValueError, match="unknown TrainArgs fields"):
        train_run("paper", 0, bogus=1)


def test_a_training_sweep_trains_one_run_per_task(tmp_path: Path) -> None:
    from stable_baselines3 import PPO

    from baselines.sweep import train_tasks
    from baselines.training import load_hyperparams

    (task,) = train_tasks([3], ["ppo"], ["paper"], total_timesteps=1, runs_dir=str(tmp_path),
                          eval_freq=0, checkpoint_freq=0, tensorboard=False)  # fmt: skip
    assert task.key == "ppo-paper-s3"
    report = run_sweep([task], tmp_path / "out", backend="process", workers=1, log=None)
    assert report.ok, (tmp_path / "out" / FAILURES).read_text()
    record = load_result(tmp_path / "out", task.key)
    hp = load_hyperparams("paper")
    # PPO trains whole rollouts: one of n_envs x n_steps env steps covers a budget of 1.
    assert record["total_timesteps"] == hp.n_envs * hp.ppo_kwargs["n_steps"]
    assert record["seed"] == 3 and Path(record["run_dir"]) == tmp_path / "ppo-paper-s3"
    model = PPO.load(record["model_path"], device="cpu")
    assert model.num_timesteps == record["total_timesteps"] and model.seed == 3
