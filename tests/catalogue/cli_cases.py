"""Catalogue, CLI: every ``auv-gym`` subcommand with bad arguments, each in a subprocess
in its own empty working folder (the sandbox).

Each call starts from cheap valid arguments (``BASE``: one HJB episode, one greedy
mission, a tiny HJB grid, 64 training steps), so that a bad argument that slips through
shows up as a quick exit 0 rather than a long run. ``{sb}`` is the sandbox, ``{pkg}`` the
package folder the CLI runs from; a case's ``setup`` makes its fixture files in the
sandbox (before the snapshot) and names them for the placeholders.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable, Mapping
from pathlib import Path

from catalogue.core import ACCEPT, REFUSE, Case

BASE: dict[str, list[str]] = {
    "evaluate": ["--full", "--agents", "HJB", "--settings", "a", "--max-sa", "1", "--random", "0",
                 "--episodes", "1", "--no-figures", "--out", "{sb}/out"],
    "demo": ["--agents", "HJB", "--settings", "a", "--max-sa", "1", "--random", "0",
             "--out", "{sb}/demo.png"],
    "plan": ["--count", "1", "--method", "greedy", "--n", "3", "--out", "{sb}/missions"],
    "solve": ["--n-r", "8", "--n-phi", "8", "--n-controls", "5"],
    "train": ["--total-timesteps", "64", "--eval-freq", "0", "--checkpoint-freq", "0",
              "--no-progress-bar", "--no-tensorboard", "--runs-dir", "{sb}/runs"],
    "figures": [],
    "sweep": ["{sb}/sweep", "--spec", "{spec}", "--backend", "process", "--workers", "1",
              "--quiet"],
}  # fmt: skip
Setup = Callable[[Path], Mapping[str, str]]


def merged(
    sub: str, over: Mapping[str, str | None], extra: tuple[str, ...] = ()
) -> tuple[str, ...]:
    """``BASE[sub]`` with the flags of ``over`` replaced (``None``: dropped) and ``extra``."""
    base = BASE[sub]
    out: list[str] = [sub]
    i = 0
    while i < len(base):
        flag = base[i]
        has_value = i + 1 < len(base) and not base[i + 1].startswith("--")
        if flag not in over:
            out += base[i : i + 2] if has_value else [flag]
        i += 2 if has_value else 1
    for flag, value in over.items():
        if value is not None:
            out += [flag, value]
    return (*out, *extra)


def cli(sub: str, name: str, over: Mapping[str, str | None], names: tuple[str, ...],
        expect: str = REFUSE, setup: Setup | None = None, extra: tuple[str, ...] = ()) -> Case:  # fmt: skip
    return Case(f"cli-{sub}", name, expect, names, argv=merged(sub, over, extra), setup=setup,
                timeout=150.0 if sub == "train" else 90.0)  # fmt: skip


# ----------------------------------------------------------------------------- fixtures
def _file(sb: Path) -> Mapping[str, str]:
    (sb / "afile.txt").write_text("not a folder\n")
    return {"file": str(sb / "afile.txt")}


def _report(sb: Path) -> Mapping[str, str]:
    (sb / "report").mkdir()
    (sb / "report" / "summary.json").write_text("{}\n")
    return {"report": str(sb / "report")}


def _dirs(sb: Path) -> Mapping[str, str]:
    (sb / "empty").mkdir()
    (sb / "x.zip").mkdir()
    (sb / "bad.zip").write_bytes(b"PK\x03\x04 definitely not a model" * 10)
    return {"empty": str(sb / "empty"), "dirzip": str(sb / "x.zip"), "badzip": str(sb / "bad.zip")}


def _missions(fixtures: Path) -> Setup:
    def setup(sb: Path) -> Mapping[str, str]:
        for name in ("bad_missions", "manifest_only", "far_missions"):
            shutil.copytree(fixtures / name, sb / name)
        return {n: str(sb / n) for n in ("bad_missions", "manifest_only", "far_missions")}

    return setup


def _with(*setups: Setup) -> Setup:
    def setup(sb: Path) -> Mapping[str, str]:
        out: dict[str, str] = {}
        for s in setups:
            out.update(s(sb))
        return out

    return setup


# ----------------------------------------------------------------------------- commands
def _shared(sub: str, fixtures: Path) -> list[Case]:
    """Arguments that evaluate and demo share."""
    ms = _missions(fixtures)
    bad: list[tuple[str, dict[str, str | None], tuple[str, ...], Setup | None]] = [
        ("--seed -1", {"--seed": "-1"}, ("--seed",), None), ("--seed abc", {"--seed": "abc"}, ("--seed",), None),
        ("--dt 0", {"--dt": "0"}, ("--dt",), None), ("--dt -1", {"--dt": "-1"}, ("--dt",), None),
        ("--dt nan", {"--dt": "nan"}, ("--dt",), None), ("--dt inf", {"--dt": "inf"}, ("--dt",), None),
        ("--dt abc", {"--dt": "abc"}, ("--dt",), None), ("--dt 1e9", {"--dt": "1e9"}, ("dt",), None),
        ("--dt 1e-9", {"--dt": "1e-9"}, ("dt",), None), ("--max-sa -1", {"--max-sa": "-1"}, ("--max-sa",), None),
        ("--random -1", {"--random": "-1"}, ("--random",), None), ("--random x", {"--random": "x"}, ("--random",), None),
        ("--mission-seed -1", {"--mission-seed": "-1"}, ("--mission-seed",), None),
        ("--torch-threads 0", {"--torch-threads": "0"}, ("--torch-threads",), None),
        ("--agents ''", {"--agents": ""}, ("--agents",), None), ("--agents ','", {"--agents": ","}, ("--agents",), None),
        ("--agents bogus", {"--agents": "bogus"}, ("--agents",), None), ("--agents HJB,HJB", {"--agents": "HJB,HJB"}, ("--agents",), None),
        ("--agents PPO-bogus", {"--agents": "PPO-bogus"}, ("--agents",), None),
        ("--agents /nonexistent.zip", {"--agents": "/nonexistent.zip"}, ("/nonexistent.zip",), None),
        ("--agents a damaged .zip", {"--agents": "{badzip}"}, ("bad.zip",), _dirs),
        ("--agents a folder named .zip", {"--agents": "{dirzip}"}, ("x.zip",), _dirs),
        ("--models-dir /nonexistent", {"--agents": "PPO-paper", "--models-dir": "/nonexistent"}, ("/nonexistent",), None),
        ("--settings ''", {"--settings": ""}, ("--settings",), None), ("--settings z", {"--settings": "z"}, ("--settings",), None),
        ("--settings a,a", {"--settings": "a,a"}, ("--settings",), None), ("--settings ' , '", {"--settings": " , "}, ("--settings",), None),
        ("--missions-dir /nonexistent", {"--missions-dir": "/nonexistent"}, ("--missions-dir",), None),
        ("--missions-dir empty", {"--missions-dir": "{empty}"}, ("--missions-dir",), _dirs),
        ("--missions-dir a file", {"--missions-dir": "{file}"}, ("--missions-dir",), _file),
        ("--missions-dir manifest only", {"--missions-dir": "{manifest_only}"}, ("--missions-dir",), ms),
        ("--missions-dir a damaged mission", {"--missions-dir": "{bad_missions}"}, ("sa_bad.json",), ms),
        ("--missions-dir a mission at 1e15", {"--missions-dir": "{far_missions}"}, ("sa_far.json",), ms),
        ("--max-sa 0 --random 0", {"--max-sa": "0", "--random": "0"}, ("missions",), None),
    ]  # fmt: skip
    out = [cli(sub, n, o, names, setup=s) for n, o, names, s in bad]
    out.append(cli(sub, "unknown flag --bogus", {}, ("--bogus",), extra=("--bogus",)))
    out.append(cli(sub, "--seed without a value", {}, ("--seed",), extra=("--seed",)))
    return out


def evaluate_cases(fixtures: Path) -> list[Case]:
    s = "evaluate"
    out = _shared(s, fixtures)
    bad: list[tuple[str, dict[str, str | None], tuple[str, ...], Setup | None]] = [
        ("--episodes 0", {"--episodes": "0"}, ("--episodes",), None), ("--episodes -1", {"--episodes": "-1"}, ("--episodes",), None),
        ("--episodes abc", {"--episodes": "abc"}, ("--episodes",), None), ("--episodes 1.5", {"--episodes": "1.5"}, ("--episodes",), None),
        ("--episodes ''", {"--episodes": ""}, ("--episodes",), None),
        ("--out a file", {"--out": "{file}"}, ("--out",), _file), ("--out below a file", {"--out": "{file}/sub"}, ("--out",), _file),
        ("--out ''", {"--out": ""}, ("--out",), None), ("--out in shipped models", {"--out": "{pkg}/models"}, ("--out",), None),
        ("--out in shipped missions", {"--out": "{pkg}/missions/report"}, ("--out",), None),
        ("--out holding a report without --force", {"--out": "{report}"}, ("--force",), _report),
    ]  # fmt: skip
    out += [cli(s, n, o, names, setup=st) for n, o, names, st in bad]
    out.append(cli(s, "valid tiny run", {}, (), ACCEPT))
    return out


def demo_cases(fixtures: Path) -> list[Case]:
    s = "demo"
    out = _shared(s, fixtures)
    bad: list[tuple[str, dict[str, str | None], tuple[str, ...], Setup | None]] = [
        ("--out x.txt", {"--out": "{sb}/x.txt"}, ("--out",), None), ("--out a folder", {"--out": "{empty}"}, ("--out",), _dirs),
        ("--out ''", {"--out": ""}, ("--out",), None), ("--out in shipped models", {"--out": "{pkg}/models/x.png"}, ("--out",), None),
        ("--out below a file", {"--out": "{file}/x.png"}, ("--out",), _file),
        ("--mission bogus", {"--mission": "bogus"}, ("--mission",), None),
    ]  # fmt: skip
    out += [cli(s, n, o, names, setup=st) for n, o, names, st in bad]
    out.append(
        cli(s, "--episodes (not a demo flag)", {}, ("--episodes",), extra=("--episodes", "3"))
    )
    out.append(cli(s, "valid tiny run", {}, (), ACCEPT))
    return out


def _clash(sb: Path) -> Mapping[str, str]:
    d = sb / "clash"
    d.mkdir()
    (d / "sa_greedy_s0.json").write_text('{"keep": "me"}')
    return {"clash": str(d)}


def _bad_manifest(sb: Path) -> Mapping[str, str]:
    d = sb / "badman"
    d.mkdir()
    (d / "manifest.json").write_text("{ this is not json")
    return {"badman": str(d)}


def plan_cases() -> list[Case]:
    s = "plan"
    bad: list[tuple[str, dict[str, str | None], tuple[str, ...], Setup | None]] = [
        ("--count 0", {"--count": "0"}, ("--count",), None), ("--count -2", {"--count": "-2"}, ("--count",), None),
        ("--count x", {"--count": "x"}, ("--count",), None), ("--seed -1", {"--seed": "-1"}, ("--seed",), None),
        ("--method bogus", {"--method": "bogus"}, ("--method",), None), ("--method ''", {"--method": ""}, ("--method",), None),
        ("--method PAPER", {"--method": "PAPER"}, ("--method",), None), ("--n 0", {"--n": "0"}, ("--n",), None),
        ("--n 1", {"--n": "1"}, ("n",), None), ("--n 2.5", {"--n": "2.5"}, ("--n",), None),
        ("--d-r 0", {"--d-r": "0"}, ("--d-r",), None), ("--d-r -1", {"--d-r": "-1"}, ("--d-r",), None),
        ("--d-r nan", {"--d-r": "nan"}, ("--d-r",), None), ("--d-r inf", {"--d-r": "inf"}, ("--d-r",), None),
        ("--v-r 0", {"--v-r": "0"}, ("--v-r",), None), ("--v-r nan", {"--v-r": "nan"}, ("--v-r",), None),
        ("--v-r 1e9 (missions cap v_r at 1e4)", {"--v-r": "1e9"}, ("v_r", "v-r"), None),
        ("--d-r 1e9 (missions cap d_r at 1e4)", {"--d-r": "1e9"}, ("d_r", "d-r"), None),
        ("--out a file", {"--out": "{file}"}, ("--out",), _file), ("--out ''", {"--out": ""}, ("--out",), None),
        ("--out shipped missions without --force", {"--out": "{pkg}/missions"}, ("--force",), None),
        ("--out holding the same name without --force", {"--out": "{clash}"}, ("--force",), _clash),
        ("--out with a damaged manifest.json", {"--out": "{badman}"}, ("manifest",), _bad_manifest),
    ]  # fmt: skip
    out = [cli(s, n, o, names, setup=st) for n, o, names, st in bad]
    out.append(cli(s, "--keep-history=1", {}, ("--keep-history",), extra=("--keep-history=1",)))
    out.append(cli(s, "valid tiny run", {}, (), ACCEPT))
    return out


def solve_cases() -> list[Case]:
    s = "solve"
    bad: list[tuple[str, dict[str, str | None], tuple[str, ...]]] = [
        ("--sigma 0", {"--sigma": "0"}, ("--sigma",)), ("--sigma -1", {"--sigma": "-1"}, ("--sigma",)),
        ("--sigma nan", {"--sigma": "nan"}, ("--sigma",)), ("--sigma inf", {"--sigma": "inf"}, ("--sigma",)),
        ("--sigma abc", {"--sigma": "abc"}, ("--sigma",)), ("--sigma 1e9", {"--sigma": "1e9"}, ("sigma",)),
        ("--method foo", {"--method": "foo"}, ("--method",)), ("--method ''", {"--method": ""}, ("--method",)),
        ("--n-r 1", {"--n-r": "1"}, ("n_r", "n-r")), ("--n-r -1", {"--n-r": "-1"}, ("--n-r",)),
        ("--n-r x", {"--n-r": "x"}, ("--n-r",)), ("--n-phi 3", {"--n-phi": "3"}, ("n_phi", "n-phi")),
        ("--n-phi 2", {"--n-phi": "2"}, ("n_phi", "n-phi")), ("--n-controls 2", {"--n-controls": "2"}, ("n_controls", "n-controls")),
        ("--n-controls 20001", {"--n-controls": "20001"}, ("n_controls", "n-controls")),
        ("--n-r 100000 --n-phi 100000", {"--n-r": "100000", "--n-phi": "100000"}, ("n_r", "n-r")),
    ]  # fmt: skip
    out = [cli(s, n, o, names) for n, o, names in bad]
    out.append(cli(s, "unknown flag --dt", {}, ("--dt",), extra=("--dt", "0.1")))
    out.append(cli(s, "valid tiny solve", {}, (), ACCEPT))
    return out
