"""``auv-gym sweep``: the sweep engine behind the benchmark's console script. Bad input is one
line on stderr with exit status 2; a tiny sweep on the process pool writes each task's
result (the task function's own value), and a failed task makes the exit status 1."""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from baselines.cli import main
from baselines.sweep import FAILURES, load_result
from baselines.sweep.tasks import rollout

REPO = Path(__file__).resolve().parents[1]
ROLLOUT = "baselines.sweep.tasks:rollout"

# (arguments, a fragment the one-line message must contain); "{tmp}" is a fresh folder.
BAD = [
    ("sweep", "required"),
    ("sweep {tmp}/out --spec {tmp}/missing.yml", "--spec must be an existing"),
    ("sweep {tmp}/out --spec {tmp}", "--spec '{tmp}': is a folder, not a file [EISDIR]"),
    ("sweep {tmp}/out --backend bogus", "invalid choice"),
    ("sweep {tmp}/out --workers 0 --backend process", "workers"),
    ("sweep {tmp}/out --workers two", "invalid int"),
    ("sweep {tmp}/out --backend process --address auto", "address"),
    ("sweep {tmp}/out --retries -1 --backend process", "retries"),
    ("sweep {tmp}/out --spec {tmp}/bad_key.json --backend process", "task key must match"),
]


@pytest.mark.parametrize(("args", "fragment"), BAD)
def test_bad_sweep_input_is_one_line_and_exit_2(args: str, fragment: str, tmp_path: Path) -> None:
    (tmp_path / "bad_key.json").write_text(
        json.dumps({"tasks": [{"key": "../escape", "fn": ROLLOUT, "kwargs": {"seed": 0}}]})
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    env.pop("AUV_GYM_DEBUG", None)
    res = subprocess.run(
        [sys.executable, "-m", "baselines.cli", *shlex.split(args.format(tmp=tmp_path))],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert res.returncode == 2, res.stderr
    assert len(lines) == 1 and lines[0].startswith("auv-gym sweep: error:"), res.stderr
    assert fragment.format(tmp=tmp_path) in lines[0] and "Traceback" not in res.stderr
    assert not list(tmp_path.glob("out/*.json"))  # no result, no failure list


def test_a_tiny_sweep_runs_on_the_process_pool_and_resumes(tmp_path: Path) -> None:
    spec = tmp_path / "spec.yml"
    spec.write_text(f"fn: {ROLLOUT}\ngrid: {{seed: [3, 4]}}\nkey: r{{seed}}\n"
                    "kwargs: {n_steps: 40}\n")  # fmt: skip
    out = tmp_path / "out"
    argv = ["sweep", str(out), "--spec", str(spec), "--backend", "process", "--workers", "2",
            "--quiet"]  # fmt: skip
    main(argv)  # every task finished: status 0, no SystemExit
    for seed in (3, 4):
        assert load_result(out, f"r{seed}") == rollout(seed, n_steps=40)
    stamps = {p.name: p.stat().st_mtime_ns for p in out.glob("r*.json")}
    main(argv)  # a rerun skips the finished tasks: nothing is rewritten
    assert {p.name: p.stat().st_mtime_ns for p in out.glob("r*.json")} == stamps


def test_a_failed_task_makes_the_sweep_exit_1_and_is_listed(tmp_path: Path) -> None:
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"tasks": [
        {"key": "good", "fn": ROLLOUT, "kwargs": {"seed": 1, "n_steps": 30}},
        {"key": "bad", "fn": ROLLOUT, "kwargs": {"seed": 0, "env_kwargs": {"sigma": -1}}},
    ]}))  # fmt: skip
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exc:
        main(["sweep", str(out), "--spec", str(spec), "--backend", "process", "--workers", "1",
              "--retries", "0", "--quiet"])  # fmt: skip
    assert exc.value.code == 1
    assert load_result(out, "good") == rollout(1, n_steps=30)
    (failure,) = json.loads((out / FAILURES).read_text())
    assert failure["key"] == "bad" and "sigma" in failure["error"]
