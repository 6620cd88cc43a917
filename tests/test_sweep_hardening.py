"""Sweep hardening: per-task time limits (process pool and Ray), workers that die with their
driver, specs refused by their size or a bad key template before anything is built, and
training grids checked up front.

Every sweep here runs in a subprocess with a wall-clock limit, so a regression (a task
that is never killed, a grid that is built) fails the test instead of hanging it. Process
checks read ``/proc`` (Linux); a zombie counts as dead.
"""

from __future__ import annotations

import json
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from baselines.sweep import FAILURES, MAX_TASKS, Task, grid_tasks, load_result, ray_available
from baselines.sweep.spec import tasks_from_spec
from baselines.sweep.tasks import check_tasks, rollout

REPO = Path(__file__).resolve().parents[1]
ROLLOUT = "baselines.sweep.tasks:rollout"
CALL = "subprocess:call"  # subprocess.call(args=[...]): the task's own child process

linux_only = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
needs_ray = pytest.mark.skipif(
    not ray_available() and not os.environ.get("CI"),
    reason="ray is not installed (pip install 'auv_gym[ray]'); CI runs this test",
)


def _stat(pid: int) -> list[str] | None:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return text.rsplit(")", 1)[1].split()  # fields after "pid (comm)": state, ppid, ...


def alive(pid: int) -> bool:
    fields = _stat(pid)
    return fields is not None and fields[0] != "Z"


def children(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        fields = _stat(int(d.name)) if d.name.isdigit() else None
        if fields is not None and int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(d.name))
    return out


def wait_until(cond: object, seconds: float) -> bool:
    """Poll ``cond()`` until it is true or ``seconds`` have passed; its last value."""
    deadline = time.monotonic() + seconds
    while not cond():  # type: ignore[operator]
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def sleeper(pid_file: Path, seconds: int = 600) -> dict[str, object]:
    """Keywords of ``subprocess.call``: a shell that logs its pid, then becomes ``sleep``."""
    return {"args": ["sh", "-c", f"echo $$ >> {shlex.quote(str(pid_file))}; exec sleep {seconds}"]}


def env() -> dict[str, str]:
    e = {**os.environ, "PYTHONPATH": str(REPO)}
    e.pop("AUV_GYM_DEBUG", None)
    return e


def cli(args: list[str], cwd: Path, timeout: float = 180) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "baselines.cli", *args], cwd=cwd, env=env(),
                          capture_output=True, text=True, timeout=timeout)  # fmt: skip


def pids(path: Path) -> list[int]:
    return [int(x) for x in path.read_text().split()] if path.exists() else []


# ------------------------------------------------------------------------- time limits
def test_a_task_past_its_time_limit_is_killed_with_its_group_retried_and_listed(
    tmp_path: Path,
) -> None:
    """``own`` has its spec's ``timeout: 1``; ``default`` gets ``--task-timeout 2``. Each
    attempt is killed (its ``sleep`` child too), retried once, then listed; the rollout
    beside them finishes. The old sweep had no limit (and no flag): it waited for ever."""
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"tasks": [
        {"key": "own", "fn": CALL, "kwargs": sleeper(tmp_path / "own.pids"), "timeout": 1},
        {"key": "default", "fn": CALL, "kwargs": sleeper(tmp_path / "default.pids")},
        {"key": "r7", "fn": ROLLOUT, "kwargs": {"seed": 7, "n_steps": 40}, "timeout": 300},
    ]}))  # fmt: skip
    out = tmp_path / "out"
    res = cli(["sweep", str(out), "--spec", str(spec), "--backend", "process", "--workers", "2",
               "--retries", "1", "--task-timeout", "2", "--quiet"], tmp_path)  # fmt: skip
    assert res.returncode == 1, res.stderr
    failures = {f["key"]: f for f in json.loads((out / FAILURES).read_text())}
    assert sorted(failures) == ["default", "own"]
    assert "timed out after 1 s" in failures["own"]["error"]
    assert "timed out after 2 s" in failures["default"]["error"]
    assert failures["own"]["attempts"] == failures["default"]["attempts"] == 2
    assert load_result(out, "r7") == rollout(7, n_steps=40)
    for name in ("own", "default"):
        started = pids(tmp_path / f"{name}.pids")
        assert len(started) == 2  # one child per attempt: it was retried once
        assert not [p for p in started if alive(p)], f"{name}: a task's child outlived its kill"


def test_timeouts_are_checked_up_front(tmp_path: Path) -> None:
    spec = tmp_path / "spec.yml"
    spec.write_text(f"tasks: [{{key: a, fn: '{ROLLOUT}', kwargs: {{seed: 0}}}}]\n")
    for bad in ("0", "-3", "nan", "inf", "1e300"):
        res = cli(["sweep", str(tmp_path / "out"), "--spec", str(spec), "--task-timeout", bad,
                   "--backend", "process"], tmp_path)  # fmt: skip
        lines = res.stderr.strip().splitlines()
        assert res.returncode == 2 and len(lines) == 1 and "task_timeout" in lines[0], bad
        assert not (tmp_path / "out").exists()
    for bad in (-1, "x", True, 0):
        with pytest.raises(ValueError, match="timeout"):
            tasks_from_spec({"fn": ROLLOUT, "grid": {"seed": [0]}, "key": "s{seed}",
                             "timeout": bad})  # fmt: skip
    with pytest.raises(ValueError, match="timeout"):
        Task("a", ROLLOUT, {"seed": 0}, timeout=0.0)
    spec_tasks = tasks_from_spec({"timeout": 5, "tasks": [
        {"key": "a", "fn": ROLLOUT, "timeout": 2}, {"key": "b", "fn": ROLLOUT}]})  # fmt: skip
    assert [t.timeout for t in spec_tasks] == [2.0, 5.0]


@needs_ray
def test_ray_cancels_a_task_past_its_time_limit(tmp_path: Path) -> None:
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"tasks": [
        {"key": "hang", "fn": CALL, "kwargs": sleeper(tmp_path / "hang.pids")},
        {"key": "r3", "fn": ROLLOUT, "kwargs": {"seed": 3, "n_steps": 40}},
    ]}))  # fmt: skip
    out = tmp_path / "out"
    res = cli(["sweep", str(out), "--spec", str(spec), "--backend", "ray", "--workers", "2",
               "--retries", "1", "--task-timeout", "3", "--quiet"], tmp_path, timeout=300)  # fmt: skip
    assert res.returncode == 1, res.stderr[-2000:]
    (failure,) = json.loads((out / FAILURES).read_text())
    assert failure["key"] == "hang" and failure["attempts"] == 2
    assert "timed out after 3 s" in failure["error"]
    assert load_result(out, "r3") == rollout(3, n_steps=40)
    assert len(pids(tmp_path / "hang.pids")) == 2


# ------------------------------------------------------------------ workers die with the driver
def start_sweep(tmp_path: Path, n: int) -> tuple[subprocess.Popen[bytes], list[Path]]:
    files = [tmp_path / f"t{i}.pids" for i in range(n)]
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"tasks": [
        {"key": f"t{i}", "fn": CALL, "kwargs": sleeper(f)} for i, f in enumerate(files)]}))  # fmt: skip
    proc = subprocess.Popen(
        [sys.executable, "-m", "baselines.cli", "sweep", str(tmp_path / "out"), "--spec", str(spec),
         "--backend", "process", "--workers", str(n), "--quiet"],
        cwd=tmp_path, env=env(), start_new_session=True, preexec_fn=default_sigint,
        stdout=subprocess.DEVNULL, stderr=(tmp_path / "driver.err").open("wb"),
    )  # fmt: skip
    return proc, files


def default_sigint() -> None:
    """In the child before exec: Ctrl-C's default action. A shell without job control starts
    a background job (``cmd &``, e.g. a CI runner's) with SIGINT ignored, a child inherits
    that, and Python then installs no KeyboardInterrupt handler: the driver would rightly
    ignore the test's SIGINT (seen: it waited in poll past the time limit)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def wait_or_explain(proc: subprocess.Popen[bytes], seconds: float, err: Path) -> None:
    """``proc.wait(seconds)``; past it, fail naming where the driver's threads sleep (their
    ``/proc`` wait channels) and the end of its stderr, instead of a bare timeout."""
    try:
        proc.wait(timeout=seconds)
    except subprocess.TimeoutExpired:
        tasks = Path(f"/proc/{proc.pid}/task")
        where = (
            {t.name: (t / "wchan").read_text() for t in tasks.iterdir()} if tasks.is_dir() else {}
        )
        tail = err.read_bytes()[-1500:].decode(errors="replace") if err.exists() else ""
        pytest.fail(f"the driver lived {seconds:g} s past the signal; threads wait in {where}; "
                    f"its stderr ends: {tail!r}")  # fmt: skip


@linux_only
@pytest.mark.parametrize("signum", [signal.SIGKILL, signal.SIGINT])
def test_workers_and_their_tasks_die_with_the_driver(tmp_path: Path, signum: int) -> None:
    """SIGKILL (nothing of the driver runs) or Ctrl-C's SIGINT to the driver alone: every
    pool worker and the tasks' own children are gone within seconds. Before, SIGKILL left
    the workers running their tasks to the end, as orphans."""
    proc, files = start_sweep(tmp_path, 2)
    workers: list[int] = []
    try:
        assert wait_until(lambda: all(pids(f) for f in files), 120), "the tasks never started"
        workers = children(proc.pid)
        assert len(workers) >= 2
        os.kill(proc.pid, signum)  # the driver only, not its process group
        # Killing two workers takes well under a second; 120 s only allows for a loaded host.
        wait_or_explain(proc, 120, tmp_path / "driver.err")
        everyone = workers + [p for f in files for p in pids(f)]
        assert wait_until(lambda: not [p for p in everyone if alive(p)], 10), (
            f"outlived the driver: {[p for p in everyone if alive(p)]}"
        )
    finally:
        for p in workers + [p for f in files for p in pids(f)]:
            if alive(p):
                os.kill(p, signal.SIGKILL)


@linux_only
def test_the_watchdog_alone_kills_a_worker_whose_parent_died(tmp_path: Path) -> None:
    """The portable fallback: with the parent-death signal disabled, the parent-pid
    watchdog still kills the worker's process group when its parent dies."""
    child = (
        "import os, sys, time\n"
        "import baselines.sweep.pool as pool\n"
        "pool.set_parent_death_signal = lambda signum: False\n"
        "pool.bind_to_parent(int(sys.argv[1]))\n"
        "print(os.getpid(), flush=True)\n"
        "time.sleep(600)\n"
    )
    parent = (
        "import subprocess, sys, os\n"
        f"c = subprocess.Popen([sys.executable, '-c', {child!r}, str(os.getpid())],"
        " stdout=subprocess.PIPE, text=True)\n"
        "print(c.stdout.readline().strip(), flush=True)\n"
        "os._exit(0)\n"
    )
    res = subprocess.run([sys.executable, "-c", parent], env=env(), capture_output=True,
                         text=True, timeout=120)  # fmt: skip
    pid = int(res.stdout.strip())
    try:
        assert wait_until(lambda: not alive(pid), 10), "the watchdog did not kill the worker"
    finally:
        if alive(pid):
            os.kill(pid, signal.SIGKILL)


# ------------------------------------------------------------------ refused up front
def test_a_huge_grid_is_refused_by_its_size_before_it_is_built(tmp_path: Path) -> None:
    spec = tmp_path / "big.yml"
    spec.write_text(f"fn: '{ROLLOUT}'\nkey: 'a{{a}}-b{{b}}-c{{c}}'\ngrid:\n"
                    + "".join(f"  {n}: {list(range(60))}\n" for n in "abc"))  # fmt: skip
    res = cli(["sweep", str(tmp_path / "out"), "--spec", str(spec)], tmp_path, timeout=60)
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1, res.stderr[-2000:]
    assert "grid" in lines[0] and "216000" in lines[0] and f"MAX_TASKS = {MAX_TASKS}" in lines[0]
    assert not (tmp_path / "out").exists()
    # In-process with lazy axes (never listed): 10**18 points, refused arithmetically.
    with pytest.raises(ValueError, match="grid makes 1000000000000000000 tasks"):
        grid_tasks(ROLLOUT, {"a": range(10**9), "b": range(10**9)}, "{a}-{b}")
    # YAML aliases: nine short lines, 10**8 values once written out.
    chain = "".join(f"    - &l{i} [{', '.join([f'*l{i - 1}'] * 10)}]\n" for i in range(1, 9))
    spec.write_text(f"fn: '{ROLLOUT}'\nkey: 's{{seed}}'\ngrid: {{seed: [0]}}\n"
                    f"kwargs:\n  pad:\n    - &l0 [0]\n{chain}")  # fmt: skip
    res = cli(["sweep", str(tmp_path / "out"), "--spec", str(spec)], tmp_path, timeout=60)
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1, res.stderr[-2000:]
    assert "written out" in lines[0] and "5000000" in lines[0]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("template", ["s{seed.real}", "s{seed[1]}", "s{}", "s{0}", "s{seed",
                                      "s{seed!z}", "s{seed:q}"])  # fmt: skip
def test_a_bad_key_template_is_one_line_and_exit_2(template: str, tmp_path: Path) -> None:
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"fn": ROLLOUT, "grid": {"seed": [1, 2]}, "key": template}))
    res = cli(["sweep", str(tmp_path / "out"), "--spec", str(spec)], tmp_path, timeout=60)
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1, res.stderr
    assert template in lines[0] and "{seed}" in lines[0] and "Traceback" not in res.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("args", "names"), [
    (["--seeds", "4", "-2"], ("seed", ">= 0")),
    (["--presets", "paper", "nosuch_setting"], ("preset", "nosuch_setting", "paper")),
    (["--algos", "a2c"], ("algo", "a2c")),
    (["--total-timesteps", "-64"], ("total_timesteps",)),
])  # fmt: skip
def test_a_bad_training_grid_is_refused_before_any_task(
    args: list[str], names: tuple[str, ...], tmp_path: Path
) -> None:
    """Before, these ran as tasks that failed (exit 1, a failures.json); now: exit 2, one
    line, nothing written."""
    res = cli(["sweep", str(tmp_path / "out"), "--runs-dir", str(tmp_path / "runs"),
               "--backend", "process", "--retries", "0", *args], tmp_path)  # fmt: skip
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1, res.stderr
    assert all(n in lines[0] for n in names), lines[0]
    assert not (tmp_path / "out").exists() and not (tmp_path / "runs").exists()


def test_a_spec_task_of_a_builtin_with_bad_keywords_is_refused_up_front(tmp_path: Path) -> None:
    spec = tmp_path / "spec.yml"
    spec.write_text(f"tasks: [{{key: r, fn: '{ROLLOUT}', kwargs: {{seed: 0, n_stpes: 5}}}}]\n")
    res = cli(["sweep", str(tmp_path / "out"), "--spec", str(spec)], tmp_path, timeout=60)
    assert res.returncode == 2 and "n_stpes" in res.stderr and "task r" in res.stderr
    # A misspelt required keyword is named as unknown, not only as the missing one.
    with pytest.raises(ValueError, match=r"unknown keywords \['sed'\]"):
        check_tasks([Task("r", ROLLOUT, {"sed": 1})])


def test_the_runs_folder_is_checked_only_where_the_runs_are_written(tmp_path: Path) -> None:
    """On an existing Ray cluster (an address) the runs folder lives on the workers'
    machines: the driver checks it only for a local sweep."""
    (tmp_path / "afile").write_text("x")
    task = Task("t", "baselines.sweep.tasks:train_run",
                {"preset": "paper", "seed": 0, "runs_dir": str(tmp_path / "afile" / "runs")})  # fmt: skip
    with pytest.raises(ValueError, match="runs_dir .*afile.*not a folder"):
        check_tasks([task])
    check_tasks([task], local=False)


@pytest.mark.parametrize("name", ["r1.json", FAILURES, ".sweep.lock"])
def test_a_folder_where_a_sweep_file_goes_is_named_up_front(name: str, tmp_path: Path) -> None:
    spec = tmp_path / "spec.yml"
    spec.write_text(f"fn: '{ROLLOUT}'\ngrid: {{seed: [1, 2]}}\nkey: 'r{{seed}}'\n"
                    "kwargs: {n_steps: 20}\n")  # fmt: skip
    out = tmp_path / "out"
    (out / name).mkdir(parents=True)
    res = cli(["sweep", str(out), "--spec", str(spec), "--backend", "process", "--workers", "1"],
              tmp_path, timeout=120)  # fmt: skip
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1, res.stderr
    assert str(out / name) in lines[0] and "not a regular file" in lines[0]
    assert ".tmp" not in lines[0] and sorted(p.name for p in out.iterdir()) == [name]
