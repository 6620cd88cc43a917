"""Catalogue, CLI: ``auv-gym sweep`` with bad arguments and bad sweep files.

The valid base call runs one trivial task (``json:dumps``) on a one-process pool, so a
bad argument that slips through shows up as a quick exit 0. A refusal must leave the
sandbox untouched: no output folder, no ``.sweep.lock``.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Mapping
from pathlib import Path

from catalogue.cli_cases import cli
from catalogue.core import ACCEPT, REFUSE, REPO, Case, Wrong

_GOOD = {"tasks": [{"key": "t", "fn": "json:dumps", "kwargs": {"obj": [1, 2]}}]}

#: Sweep files (name -> text); each must be refused naming ``names``.
_SPECS: dict[str, tuple[str, tuple[str, ...]]] = {
    "spec task kwargs a list": (
        "tasks:\n  - {key: t, fn: 'json:dumps', kwargs: [1, 2]}\n", ("kwargs",)),
    "spec grid kwargs a list": (
        "fn: 'json:dumps'\nkey: 's{seed}'\ngrid: {seed: [0]}\nkwargs: [1]\n", ("kwargs",)),
    "spec grid value a scalar": ("fn: 'json:dumps'\nkey: 's{seed}'\ngrid: {seed: 3}\n", ("grid",)),
    "spec grid a list": ("fn: 'json:dumps'\nkey: 's{seed}'\ngrid: [[seed, 3]]\n", ("grid",)),
    "spec grid key names no grid field": (
        "fn: 'json:dumps'\nkey: 's{sed}'\ngrid: {seed: [0]}\n", ("sed", "key")),
    "spec bad YAML": ("tasks: [unclosed\n", ("spec.yml",)),
    "spec null": ("null\n", ("mapping",)),
    "spec no tasks": ("{}\n", ("no tasks",)),
    "spec unknown field": ("tasks: []\ngrdi: {}\n", ("grdi",)),
    "spec task without fn": ("tasks:\n  - {key: t}\n", ("fn",)),
    "spec task key a path": ("tasks:\n  - {key: ../evil, fn: 'json:dumps'}\n", ("key",)),
    "spec fn without a colon": ("tasks:\n  - {key: t, fn: dumps}\n", ("fn",)),
    "spec duplicate keys": (
        "tasks:\n  - {key: t, fn: 'json:dumps'}\n  - {key: t, fn: 'json:dumps'}\n", ("unique",)),
    "spec reserved key": ("tasks:\n  - {key: failures, fn: 'json:dumps'}\n", ("reserved",)),
    # Key templates: fields that are not plain grid names, bad syntax, not a string.
    **{f"spec key template {k}": (f"fn: 'json:dumps'\nkey: '{k}'\ngrid: {{obj: [4, 5]}}\n",
                                  (k, "{obj}")) for k in (
        "o{obj.imag}", "o{obj[0]}", "o{}", "o{1}", "o{obj!x}", "o}{obj", "o{obj:y}", "o{obj")},
    "spec key template a number": ("fn: 'json:dumps'\nkey: 5\ngrid: {obj: [4]}\n", ("key",)),
    # Sizes: refused by the product of the axes / the written-out values, before building.
    "spec grid of 20^4 points": (
        "fn: 'json:dumps'\nkey: 'o{a}{b}{c}{d}'\ngrid:\n"
        + "".join(f"  {n}: {list(range(20))}\n" for n in "abcd"), ("grid", "MAX_TASKS")),
    "spec grid of 400 x 400 points": (
        "fn: 'json:dumps'\nkey: 'o{a}-{b}'\ngrid:\n"
        + "".join(f"  {n}: {list(range(400))}\n" for n in "ab"), ("grid", "MAX_TASKS")),
    "spec kwargs an alias bomb": (
        "fn: 'json:dumps'\nkey: 'o{obj}'\ngrid: {obj: [1, 2]}\nkwargs:\n  skipkeys:\n"
        "    - &a0 [x, y, z]\n" + "".join(
            f"    - &a{i} [{', '.join([f'*a{i - 1}'] * 30)}]\n" for i in range(1, 6)),
        ("written out", "aliases")),
    # Time limits in the spec.
    "spec timeout -2": ("timeout: -2\n" + "tasks:\n  - {key: t, fn: 'json:dumps'}\n", ("timeout",)),
    "spec timeout 'soon'": ("timeout: soon\ntasks:\n  - {key: t, fn: 'json:dumps'}\n",
                            ("timeout",)),
    "spec task timeout 0": ("tasks:\n  - {key: t, fn: 'json:dumps', timeout: 0}\n",
                            ("timeout",)),
    "spec task timeout .nan": ("tasks:\n  - {key: t, fn: 'json:dumps', timeout: .nan}\n",
                               ("timeout",)),
    "spec task unknown field": ("tasks:\n  - {key: t, fn: 'json:dumps', timeot: 3}\n",
                                ("timeot",)),
    # Keywords of a built-in task function, checked before anything runs.
    "spec rollout with an unknown keyword": (
        "tasks:\n  - {key: t, fn: 'baselines.sweep.tasks:rollout', kwargs: {sed: 1}}\n",
        ("sed",)),
    "spec train_run with a negative seed": (
        "tasks:\n  - {key: t, fn: 'baselines.sweep.tasks:train_run',"
        " kwargs: {preset: paper, seed: -4}}\n", ("seed",)),
    "spec train_run with an unknown preset": (
        "tasks:\n  - {key: t, fn: 'baselines.sweep.tasks:train_run',"
        " kwargs: {preset: not_a_setting, seed: 0}}\n", ("not_a_setting", "preset")),
}  # fmt: skip


def _spec(text: str | None = None) -> object:
    def setup(sb: Path) -> Mapping[str, str]:
        path = sb / "spec.yml"
        path.write_text(json.dumps(_GOOD) if text is None else text)
        (sb / "afile.txt").write_text("not a folder\n")
        return {"spec": str(path), "file": str(sb / "afile.txt")}

    return setup


def _clash(sb: Path) -> Mapping[str, str]:
    names = _spec()(sb)  # type: ignore[operator]
    (sb / "sweep").mkdir()
    other = {"key": "t", "fn": "json:loads", "kwargs": {"s": "1"}, "result": 1}
    (sb / "sweep" / "t.json").write_text(json.dumps(other))
    return names


def _blocked(name: str, fifo: bool = False) -> object:
    """The base spec, with a folder (or a FIFO) where the sweep's file ``name`` goes."""

    def setup(sb: Path) -> Mapping[str, str]:
        names = _spec()(sb)  # type: ignore[operator]
        (sb / "sweep").mkdir()
        if fifo:
            os.mkfifo(sb / "sweep" / name)
        else:
            (sb / "sweep" / name).mkdir()
        return names

    return setup


def _grid_cases() -> list[Case]:
    """The training grid (no --spec): every run's arguments checked before any task."""
    s = "sweep"
    base = {"--spec": None, "--runs-dir": "{sb}/runs", "--retries": "0"}
    bad: list[tuple[str, dict[str, str | None], tuple[str, ...], tuple[str, ...]]] = [
        ("--seeds -5", {"--seeds": "-5"}, ("seed",), ()),
        ("--seeds 2 -9", {}, ("seed",), ("--seeds", "2", "-9")),
        ("--seeds 3 3", {}, ("unique",), ("--seeds", "3", "3")),
        ("--presets bogus_entry", {"--presets": "bogus_entry"}, ("bogus_entry",), ()),
        ("--presets paper no_such", {}, ("no_such",), ("--presets", "paper", "no_such")),
        ("--algos dqn", {"--algos": "dqn"}, ("algo", "dqn"), ()),
        ("--algos ppo a2c", {}, ("algo", "a2c"), ("--algos", "ppo", "a2c")),
        ("--total-timesteps -1", {"--total-timesteps": "-1"}, ("total_timesteps",), ()),
        ("--runs-dir a file", {"--runs-dir": "{file}"}, ("runs_dir",), ()),
    ]  # fmt: skip
    return [cli(s, f"train grid {n}", {**base, **o}, names, setup=_spec(), extra=extra)  # type: ignore[arg-type]
            for n, o, names, extra in bad]  # fmt: skip


def _timeout_cases() -> list[Case]:
    s = "sweep"
    out = [cli(s, f"--task-timeout {v}", {"--task-timeout": v}, ("task_timeout", "--task-timeout"),
               setup=_spec())  # type: ignore[arg-type]
           for v in ("0", "-0.5", "nan", "-inf", "2e7", "soon")]  # fmt: skip
    out.append(cli(s, "--task-timeout 30", {"--task-timeout": "30"}, (), ACCEPT, setup=_spec()))  # type: ignore[arg-type]
    for name in ("t.json", "failures.json", ".sweep.lock"):
        out.append(cli(s, f"a folder where {name} goes", {}, (name, "not a regular file"),
                       setup=_blocked(name)))  # type: ignore[arg-type]  # fmt: skip
    out.append(cli(s, "a FIFO where t.json goes", {}, ("t.json", "not a regular file"),
                   setup=_blocked("t.json", fifo=True)))  # type: ignore[arg-type]  # fmt: skip
    return out


def sweep_cases() -> list[Case]:
    s = "sweep"
    bad: list[tuple[str, dict[str, str | None], tuple[str, ...]]] = [
        ("--workers 0", {"--workers": "0"}, ("workers",)),
        ("--workers -1", {"--workers": "-1"}, ("workers",)),
        ("--workers x", {"--workers": "x"}, ("--workers",)),
        ("--retries -1", {"--retries": "-1"}, ("retries",)),
        ("--cpus-per-task 0", {"--cpus-per-task": "0"}, ("cpus_per_task", "cpus-per-task")),
        ("--cpus-per-task nan", {"--cpus-per-task": "nan"}, ("cpus_per_task", "cpus-per-task")),
        ("--backend slurm", {"--backend": "slurm"}, ("--backend",)),
        ("--address with the process pool", {"--address": "auto"}, ("address",)),
        ("--spec missing", {"--spec": "{sb}/missing.yml"}, ("--spec",)),
        ("--spec a folder", {"--spec": "{sb}"}, ("--spec",)),
    ]  # fmt: skip
    out = [cli(s, n, o, names, setup=_spec()) for n, o, names in bad]  # type: ignore[arg-type]
    for name, (text, names) in _SPECS.items():
        out.append(cli(s, name, {}, names, setup=_spec(text)))  # type: ignore[arg-type]
    rest = cli(s, "", {}, ()).argv[2:]  # the base call's flags after the out folder
    for name, where in (("out a file", "{file}"), ("out under a file", "{file}/sub")):
        out.append(Case("cli-sweep", name, REFUSE, ("afile.txt", "not a folder"),
                        argv=("sweep", where, *rest), setup=_spec()))  # type: ignore[arg-type]  # fmt: skip
    out.append(cli(s, "another task's result under the key", {}, ("overwrite",), setup=_clash))
    out.append(cli(s, "valid spec", {}, (), ACCEPT, setup=_spec()))  # type: ignore[arg-type]
    return [*out, *_grid_cases(), *_timeout_cases()]


# ------------------------------------------------------- hangs, orphans and resumes (in-process)
_TRAIN_HP = {"tiny": {"env_kwargs": {"random_mission_waypoints": 2, "v_r": 0.5, "dt": 0.05,
                                     "max_time": 4.0},
                      "n_envs": 2, "n_timesteps": 4000, "normalize_reward": False,
                      "policy": "MlpPolicy", "n_steps": 64, "batch_size": 64, "n_epochs": 1,
                      "policy_kwargs": {"net_arch": [8]}}}  # fmt: skip


def _sweep(folder: Path, tasks: list[dict[str, object]], *flags: str) -> list[str]:
    spec = folder / "spec.json"
    spec.write_text(json.dumps({"tasks": tasks}))
    return [sys.executable, "-m", "baselines.cli", "sweep", str(folder / "out"), "--spec", str(spec),
            "--backend", "process", "--quiet", *flags]  # fmt: skip


def _env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "AUV_GYM_DEBUG"}
    return {**env, "PYTHONPATH": str(REPO)}


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _children(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        with contextlib.suppress(OSError, ValueError, IndexError):
            if int((d / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(d.name))
    return [p for p in out if _alive(p)]


def _poll(cond: Callable[[], object], seconds: float) -> bool:
    deadline = time.monotonic() + seconds
    while not cond():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def _hang(per_task: bool) -> Callable[[], None]:
    """A task that sleeps for ever, limited by the flag (or its spec field): killed,
    retried once, listed; the sweep exits 1 within its limit."""

    def run() -> None:
        with tempfile.TemporaryDirectory() as tmp:
            task: dict[str, object] = {"key": "nap", "fn": "subprocess:call",
                                       "kwargs": {"args": ["sleep", "900"]}}  # fmt: skip
            flags = ["--workers", "1", "--retries", "1"]
            if per_task:
                task["timeout"] = 1.5
            else:
                flags += ["--task-timeout", "1.5"]
            try:
                cp = subprocess.run(_sweep(Path(tmp), [task], *flags), env=_env(),
                                    capture_output=True, text=True, timeout=120)  # fmt: skip
            except subprocess.TimeoutExpired:
                raise Wrong("the sweep never killed its sleeping task") from None
            failures = json.loads((Path(tmp) / "out" / "failures.json").read_text())
            if cp.returncode != 1 or [f["attempts"] for f in failures] != [2]:
                raise Wrong(f"exit {cp.returncode}, failures {failures}")
            if "timed out after 1.5 s" not in failures[0]["error"]:
                raise Wrong(f"failure does not say it timed out: {failures[0]['error'][-200:]}")

    return run


def _orphans() -> None:
    """SIGKILL to the driver alone: its workers and their tasks' children die within 10 s."""
    with tempfile.TemporaryDirectory() as tmp:
        tasks = [{"key": f"n{i}", "fn": "subprocess:call", "kwargs": {"args": ["sleep", "901"]}}
                 for i in range(3)]  # fmt: skip
        proc = subprocess.Popen(_sweep(Path(tmp), tasks, "--workers", "3"), env=_env(),
                                start_new_session=True, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)  # fmt: skip
        everyone: list[int] = []
        try:
            if not _poll(lambda: len([c for w in _children(proc.pid) for c in _children(w)]) >= 3,
                         120):  # fmt: skip
                raise Wrong("the three sleeping tasks never started")
            workers = _children(proc.pid)
            everyone = workers + [c for w in workers for c in _children(w)]
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
            if not _poll(lambda: not any(map(_alive, everyone)), 10):
                raise Wrong(f"outlived the driver: {[p for p in everyone if _alive(p)]}")
        finally:
            for p in [proc.pid, *everyone]:
                if _alive(p):
                    os.kill(p, signal.SIGKILL)


def _resume() -> None:
    """A training sweep SIGKILLed after its run's first checkpoint resumes from it."""
    import yaml

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "hp.yml").write_text(yaml.safe_dump(_TRAIN_HP))
        kwargs = {"preset": "tiny", "seed": 2, "hyperparams": str(folder / "hp.yml"),
                  "total_timesteps": 4096, "runs_dir": str(folder / "runs"),
                  "checkpoint_freq": 128, "eval_freq": 0, "tensorboard": False}  # fmt: skip
        argv = _sweep(folder, [{"key": "run", "fn": "baselines.sweep.tasks:train_run",
                                "kwargs": kwargs}], "--workers", "1", "--retries", "0")  # fmt: skip
        proc = subprocess.Popen(argv, env=_env(), start_new_session=True,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
        ckpts = folder / "runs" / "ppo-tiny-s2" / "checkpoints"
        workers: list[int] = []
        try:
            if not _poll(lambda: list(ckpts.glob("ppo_*_steps.zip")), 300):
                raise Wrong("no checkpoint appeared")
            workers = _children(proc.pid)
            os.killpg(proc.pid, signal.SIGKILL)
        finally:
            proc.wait(timeout=30)
        if not _poll(lambda: not any(map(_alive, workers)), 10):
            raise Wrong("the training worker outlived its SIGKILLed driver")
        if (ckpts.parent / "model.json").exists():
            raise Wrong("the run finished before the kill: nothing was tested")
        cp = subprocess.run(argv, env=_env(), capture_output=True, text=True, timeout=400)
        if cp.returncode != 0:
            raise Wrong(f"rerun exit {cp.returncode}: "
                        f"{(folder / 'out' / 'failures.json').read_text()[-300:]}")  # fmt: skip
        record = json.loads((folder / "out" / "run.json").read_text())["result"]
        if not record.get("resumed_from") or record.get("total_timesteps") != 4096:
            raise Wrong(
                f"not resumed: {record.get('resumed_from')}, {record.get('total_timesteps')}"
            )


def sweep_process_cases() -> list[Case]:
    """Sweeps in subprocesses, each with a wall-clock limit (a hang is a defect)."""
    a = "cli-sweep"  # subprocess sweeps, classified in-process
    return [
        Case(a, "a sleeping task with --task-timeout 1.5", ACCEPT, run=_hang(per_task=False)),
        Case(a, "a sleeping task with its spec timeout 1.5", ACCEPT, run=_hang(per_task=True)),
        Case(a, "SIGKILL of the driver with 3 sleeping tasks", ACCEPT, run=_orphans),
        Case(a, "SIGKILL of a training sweep, then a rerun", ACCEPT, run=_resume),
    ]
