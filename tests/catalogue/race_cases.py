"""Catalogue, CLI races (issue 16): ``auv-gym`` commands started together on one output,
as real concurrent processes. Documented answer: one of them writes, every other one is
refused in one line with exit status 2 (the folder or the manifest is claimed under an
exclusive lock); a silent replacement, or a manifest that lost an entry, is a wrong
result.

Each case runs in a temporary folder with the package of this checkout (nothing shipped
is written: every output is under that folder).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from catalogue.core import ACCEPT, REPO, Case, Wrong

_TABLE = "setting,agent,seed,mission,score\n" + "".join(
    f"b,{a},{s},m{m},{v + 0.1 * s * m}\n"
    for m in range(3)
    for a, v, seeds in (("HJB", 0.0, (0,)), ("oracle", 1.0, (0,)), ("PPO", 0.3, (0, 1, 2)))
    for s in seeds
)
_HP = (
    "tiny:\n  env_kwargs: {random_mission_waypoints: 2, v_r: 0.6, dt: 0.05, max_time: 2.0}\n"
    "  n_envs: 2\n  n_timesteps: 128\n  n_steps: 64\n  batch_size: 64\n  n_epochs: 1\n"
    "  policy_kwargs: {net_arch: [8]}\n"
)


def _together(argvs: list[list[str]], cwd: Path, timeout: float = 240) -> list[tuple[int, str]]:
    """Start every ``auv-gym`` call at once; ``(status, last stderr line)`` of each."""
    env = {k: v for k, v in os.environ.items() if k not in ("AUV_GYM_DEBUG", "PYTHONPATH")}
    env.update(PYTHONPATH=str(REPO), OMP_NUM_THREADS="1", MPLCONFIGDIR=str(cwd / "mpl"))
    procs = [subprocess.Popen([sys.executable, "-m", "baselines.cli", *a], cwd=cwd, env=env,
                              stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True) for a in argvs]  # fmt: skip
    out = []
    for p in procs:
        try:
            _, err = p.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            p.kill()
            raise Wrong(f"a concurrent call still runs after {timeout:.0f} s") from None
        lines = [ln for ln in err.splitlines() if ln.strip()]
        out.append((p.returncode, lines[-1] if lines else ""))
    return out


def _one_wins(results: list[tuple[int, str]], what: str) -> None:
    codes = sorted(rc for rc, _ in results)
    if codes.count(0) != 1 or any(rc != 2 for rc in codes if rc != 0):
        raise Wrong(f"{what}: exit statuses {codes}, expected one 0 and the rest 2: {results}")
    refused = [line for rc, line in results if rc == 2]
    if not all(line.startswith("auv-gym ") and "error:" in line for line in refused):
        raise Wrong(f"{what}: a refusal is not one auv-gym error line: {refused}")


def _fresh(root: Path, name: str) -> Path:
    d = root / name
    d.mkdir(parents=True)
    return d


def _aggregate_race(root: Path) -> None:
    d = _fresh(root, "aggregate")
    (d / "t.csv").write_text(_TABLE)
    argv = ["aggregate", "--table", "t.csv", "--out", "agg", "--reps", "200",
            "--profile-reps", "50", "--no-plots"]  # fmt: skip
    res = _together([[*argv, "--seed", str(s)] for s in (1, 2, 3)], d)
    _one_wins(res, "three aggregates into one --out")
    seed = json.loads((d / "agg" / "aggregate.json").read_text()).get("seed")
    winner = [s for s, (rc, _) in zip((1, 2, 3), res, strict=True) if rc == 0]
    if [seed] != winner:
        raise Wrong(f"aggregate.json holds seed {seed}, but the run that exited 0 had {winner}")


def _train_race(root: Path) -> None:
    d = _fresh(root, "train")
    (d / "hp.yml").write_text(_HP)
    argv = ["train", "--preset", "tiny", "--hyperparams", "hp.yml", "--runs-dir", "runs",
            "--run-name", "same", "--eval-freq", "0", "--checkpoint-freq", "0",
            "--no-progress-bar", "--no-tensorboard"]  # fmt: skip
    res = _together([[*argv, "--seed", str(s)] for s in (0, 1)], d)
    _one_wins(res, "two trainings into one run folder")
    args = json.loads((d / "runs" / "same" / "args.json").read_text())["args"]
    winner = [s for s, (rc, _) in zip((0, 1), res, strict=True) if rc == 0]
    if [args["seed"]] != winner:
        raise Wrong(f"the run folder holds seed {args['seed']}, the winner was {winner}")


def _plan_overlap_race(root: Path) -> None:
    d = _fresh(root, "plan")
    base = ["plan", "--method", "greedy", "--n", "3", "--count", "2", "--out", "P"]
    res = _together([[*base, "--seed", s] for s in ("0", "1", "2")], d)  # s1, s2 overlap
    files = sorted(p.stem for p in (d / "P").glob("sa_*.json"))
    listed = sorted(
        m["name"] for m in json.loads((d / "P" / "manifest.json").read_text())["missions"]
    )
    if files != listed:
        raise Wrong(f"manifest.json lists {listed} but the folder holds {files}: {res}")
    if any(rc not in (0, 2) for rc, _ in res) or not files:
        raise Wrong(f"overlapping plans: {res}")


def _evaluate_race(root: Path) -> None:
    d = _fresh(root, "evaluate")
    argv = ["evaluate", "--full", "--agents", "HJB", "--max-sa", "0", "--random", "1", "--episodes", "1",
            "--settings", "a", "--no-figures", "--quiet", "--out", "rep"]  # fmt: skip
    res = _together([[*argv, "--seed", str(s)] for s in (0, 1)], d)
    _one_wins(res, "two evaluates into one --out")
    seed = json.loads((d / "rep" / "summary.json").read_text())["seed"]
    winner = [s for s, (rc, _) in zip((0, 1), res, strict=True) if rc == 0]
    if [seed] != winner:
        raise Wrong(f"summary.json holds seed {seed}, but the run that exited 0 had {winner}")


def _score_race(root: Path) -> None:
    d = _fresh(root, "score")
    argv = ["score", "heading-law", "--tier", "calm", "--out", "r.json"]
    res = _together([[*argv, "--episodes", str(n)] for n in (1, 2, 3)], d)
    _one_wins(res, "three scores into one --out")
    command = json.loads((d / "r.json").read_text())["command"]
    winner = [n for n, (rc, _) in zip((1, 2, 3), res, strict=True) if rc == 0]
    if not command.endswith(f"--episodes {winner[0]}"):
        raise Wrong(f"r.json holds {command!r}, but the run that exited 0 had --episodes {winner}")


def _demo_race(root: Path) -> None:
    d = _fresh(root, "demo")
    (d / "mine.png").write_bytes(b"the user's own figure")
    argv = ["demo", "--random", "1", "--agents", "heading-law", "--settings", "a"]
    res = _together([[*argv, "--out", "d.png", "--seed", str(s)] for s in (0, 1)], d)
    _one_wins(res, "two demos into one --out")
    ((rc, line),) = _together([[*argv, "--out", "mine.png"]], d)
    if (
        rc != 2
        or "--force" not in line
        or (d / "mine.png").read_bytes() != b"the user's own figure"
    ):
        raise Wrong(f"demo --out an existing file without --force: exit {rc}, {line!r}")


def race_cases(root: Path) -> list[Case]:
    cases = [("three aggregates into one --out", _aggregate_race),
             ("two trainings with one --run-name", _train_race),
             ("three overlapping plans into one folder", _plan_overlap_race),
             ("two evaluates with different seeds into one --out", _evaluate_race),
             ("three scores into one --out", _score_race),
             ("two demos into one --out, then one onto an existing file", _demo_race)]  # fmt: skip
    return [Case("cli-race", name, ACCEPT, run=lambda fn=fn: fn(root)) for name, fn in cases]
