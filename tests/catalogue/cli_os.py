"""Catalogue, CLI (issue 16): ``auv-gym aggregate`` through the common parser and handler,
special files (FIFOs, devices, sockets) in the loaders each command reaches, and the
``OSError`` kinds a system gives (ENAMETOOLONG, ELOOP, ENOTDIR, EISDIR, and EFBIG under
a file-size limit, which must leave an earlier report or aggregate as it was)."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path

from catalogue.cli_cases import BASE, Setup, _dirs, _file, _with, cli
from catalogue.core import ACCEPT, REFUSE, Case

#: A path component longer than any file system allows (255 bytes).
LONG = "n" * 300
TOO_LONG = ("File name too long", "ENAMETOOLONG")


def _case(area: str, name: str, argv: list[str], names: tuple[str, ...], expect: str = REFUSE,
          setup: Setup | None = None, env: tuple[tuple[str, str], ...] = (),
          fsize: int | None = None) -> Case:  # fmt: skip
    return Case(f"cli-{area}", name, expect, names, argv=tuple(argv), setup=setup, env=env,
                fsize=fsize, timeout=90.0)  # fmt: skip


# ----------------------------------------------------------------------------- fixtures
_TABLE = "setting,agent,seed,mission,score\n" + "".join(
    f"b,{a},{s},m{m},{v + 0.1 * s * m}\n"
    for m in range(3)
    for a, v, seeds in (("HJB", 0.0, (0,)), ("oracle", 1.0, (0,)), ("PPO", 0.3, (0, 1, 2)))
    for s in seeds
)
_TABLES = {
    "good": _TABLE, "short": _TABLE + "b,PPO,3,m0\n", "long": _TABLE + "b,PPO,3,m0,0.5,extra\n",
    "seed": _TABLE + "b,PPO,x,m0,0.5\n", "inf": _TABLE + "b,PPO,3,m0,inf\n",
    "header": "setting,agent,seed,mission,score\n", "nocolumn": "setting,agent,mission\nb,A,m\n",
}  # fmt: skip


def _tables(sb: Path) -> Mapping[str, str]:
    out = {}
    for name, text in _TABLES.items():
        (sb / f"{name}.csv").write_text(text)
        out[f"{name}_csv"] = str(sb / f"{name}.csv")
    (sb / "binary.csv").write_bytes(b"setting,agent\n\xff\xfe\x00garbage\n")
    out["binary_csv"] = str(sb / "binary.csv")
    return out


def _fifo(name: str) -> Setup:
    def setup(sb: Path) -> Mapping[str, str]:
        path = sb / name
        path.parent.mkdir(parents=True, exist_ok=True)
        os.mkfifo(path)
        return {"fifo": str(path), "fifo_dir": str(path.parent)}

    return setup


def _socket(sb: Path) -> Mapping[str, str]:
    path = sb / "sock.yml"
    with socket.socket(socket.AF_UNIX) as s:
        s.bind(str(path))  # the socket file stays after the close
    return {"sock": str(path)}


def _loop(sb: Path) -> Mapping[str, str]:
    (sb / "loop.yml").symlink_to("loop.yml")
    return {"loop": str(sb / "loop.yml")}


def _report_with(fixtures: Path, special: str | None = None) -> Setup:
    """A copy of the fixture report, its file ``special`` replaced by a FIFO."""

    def setup(sb: Path) -> Mapping[str, str]:
        dst = sb / "report"
        shutil.copytree(fixtures / "out", dst)
        if special is not None:
            (dst / special).unlink()
            os.mkfifo(dst / special)
        return {"report": str(dst)}

    return setup


def _scored_report(sb: Path) -> Mapping[str, str]:
    """A report folder whose scores.csv is a FIFO."""
    dst = sb / "scored"
    dst.mkdir()
    (dst / "summary.json").write_text('{"missions": {"m0": [[0, 0], [1, 1]]}}')
    os.mkfifo(dst / "scores.csv")
    return {"scored": str(dst)}


def _model_with_fifo_record(fixtures: Path) -> Setup:
    def setup(sb: Path) -> Mapping[str, str]:
        (sb / "m").mkdir()
        shutil.copy(fixtures / "ckpt" / "ppo_64_steps.zip", sb / "m" / "ppo_x.zip")
        os.mkfifo(sb / "m" / "ppo_x.json")
        return {"model": str(sb / "m" / "ppo_x.zip")}

    return setup


def _zero_mission(sb: Path) -> Mapping[str, str]:
    (sb / "zm").mkdir()
    (sb / "zm" / "sa_zero.json").symlink_to("/dev/zero")
    return {"zm": str(sb / "zm")}


def _agg_out(sb: Path) -> Mapping[str, str]:
    (sb / "agg").mkdir()
    (sb / "agg" / "aggregate.md").write_text("an earlier aggregate\n")
    return {"agg": str(sb / "agg")}


def _mpl(sb: Path) -> Mapping[str, str]:
    """A matplotlib config folder with its font cache built (so that a file-size limit
    meets the command's own files, not matplotlib's cache)."""
    env = {**os.environ, "MPLCONFIGDIR": str(sb / "mpl")}
    code = "import matplotlib.font_manager"
    subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True)
    return {"mpl": str(sb / "mpl")}


def _plan_dir(sb: Path) -> Mapping[str, str]:
    (sb / "pm").mkdir()
    return {"pm": str(sb / "pm")}


# ----------------------------------------------------------------------------- aggregate
_AGG_OK = ["--reps", "20", "--profile-reps", "10", "--no-plots"]


def aggregate_cases() -> list[Case]:
    t = _tables
    bad: list[tuple[str, list[str], tuple[str, ...], Setup | None]] = [
        ("--frobnicate", ["--table", "{good_csv}", "--frobnicate"], ("--frobnicate",), t),
        ("--reps 0", ["--table", "{good_csv}", "--reps", "0"], ("--reps",), t),
        ("--reps abc", ["--table", "{good_csv}", "--reps", "abc"], ("--reps",), t),
        ("--profile-reps -1", ["--table", "{good_csv}", "--profile-reps", "-1"], ("--profile-reps",), t),
        ("--confidence 1.5", ["--table", "{good_csv}", "--confidence", "1.5"], ("--confidence",), t),
        ("--confidence nan", ["--table", "{good_csv}", "--confidence", "nan"], ("--confidence",), t),
        ("--seed -3", ["--table", "{good_csv}", "--seed", "-3"], ("--seed",), t),
        ("no input", ["--out", "{sb}/agg"], ("no input",), None),
        ("two reports, no --out", ["{sb}/a", "{sb}/b"], ("--out",), None),
        ("--table missing", ["--table", "{sb}/missing.csv", "--out", "{sb}/agg"], ("missing.csv",), None),
        ("--table a folder", ["--table", "{empty}", "--out", "{sb}/agg"], ("empty",), _dirs),
        ("--table a short row", ["--table", "{short_csv}", "--out", "{sb}/agg"], ("line 17",), t),
        ("--table a long row", ["--table", "{long_csv}", "--out", "{sb}/agg"], ("line 17",), t),
        ("--table seed not an integer", ["--table", "{seed_csv}", "--out", "{sb}/agg"], ("seed",), t),
        ("--table score inf", ["--table", "{inf_csv}", "--out", "{sb}/agg"], ("score",), t),
        ("--table header only", ["--table", "{header_csv}", "--out", "{sb}/agg"], ("no rows",), t),
        ("--table missing column", ["--table", "{nocolumn_csv}", "--out", "{sb}/agg"], ("column",), t),
        ("--table not UTF-8", ["--table", "{binary_csv}", "--out", "{sb}/agg"], ("binary.csv",), t),
        ("--out below a file", ["--table", "{good_csv}", "--out", "{file}/sub"], ("--out",), _with(t, _file)),
        ("--out ''", ["--table", "{good_csv}", "--out", ""], ("--out",), t),
        ("--out holding an aggregate, no --force", ["--table", "{good_csv}", "--out", "{agg}"], ("--force",), _with(t, _agg_out)),
        ("--blind nobody", ["--table", "{good_csv}", "--out", "{sb}/agg", "--blind", "nobody", *_AGG_OK], ("nobody",), t),
        ("--reps 1e11 (TiB of resamples)", ["--table", "{good_csv}", "--out", "{sb}/agg", "--reps", "99999999999", "--no-plots"], ("reps",), t),
        ("--profile-reps 5e9", ["--table", "{good_csv}", "--out", "{sb}/agg", "--profile-reps", "5000000000", "--no-plots"], ("profile_reps",), t),
    ]  # fmt: skip
    out = [_case("aggregate", n, ["aggregate", *a], names, setup=s) for n, a, names, s in bad]
    out.append(_case("aggregate", "valid tiny aggregate",
                     ["aggregate", "--table", "{good_csv}", "--out", "{sb}/agg", *_AGG_OK], (),
                     ACCEPT, t))  # fmt: skip
    return out


# ----------------------------------------------------------------------------- special files
def special_file_cases(fixtures: Path) -> list[Case]:
    s = "special"
    ev = lambda over, extra=(): list(cli("evaluate", "", over, (), extra=extra).argv)  # noqa: E731
    demo = lambda over: list(cli("demo", "", over, ()).argv)  # noqa: E731
    train = lambda over: list(cli("train", "", over, ()).argv)  # noqa: E731
    rows: list[tuple[str, list[str], tuple[str, ...], Setup | None]] = [
        ("evaluate --agents a FIFO .zip", ev({"--agents": "{fifo}"}), ("pipe.zip",), _fifo("pipe.zip")),
        ("evaluate --agents a model whose record is a FIFO", ev({"--agents": "{model}"}), ("ppo_x.json",),
         _model_with_fifo_record(fixtures)),
        ("evaluate --missions-dir with a mission linked to /dev/zero", ev({"--missions-dir": "{zm}"}),
         ("sa_zero.json",), _zero_mission),
        ("demo --missions-dir with a FIFO mission", demo({"--missions-dir": "{fifo_dir}"}), ("sa_pipe.json",),
         _fifo("ms/sa_pipe.json")),
        ("train --hyperparams /dev/zero", train({"--hyperparams": "/dev/zero"}), ("/dev/zero",), None),
        ("train --hyperparams a socket", train({"--hyperparams": "{sock}"}), ("sock.yml",), _socket),
        ("train --resume a FIFO", train({"--resume": "{fifo}"}), ("ck.zip",), _fifo("ck.zip")),
        ("figures: episodes.csv a FIFO", ["figures", "{report}"], ("episodes.csv",),
         _report_with(fixtures, "episodes.csv")),
        ("figures: trajectories.npz a FIFO", ["figures", "{report}"], ("trajectories.npz",),
         _report_with(fixtures, "trajectories.npz")),
        ("figures: summary.json a FIFO", ["figures", "{report}"], ("summary.json",),
         _report_with(fixtures, "summary.json")),
        ("aggregate --table a FIFO", ["aggregate", "--table", "{fifo}", "--out", "{sb}/agg"], ("t.csv",),
         _fifo("t.csv")),
        ("aggregate: a report whose scores.csv is a FIFO", ["aggregate", "{scored}", "--out", "{sb}/agg"],
         ("scores.csv",), _scored_report),
        ("sweep --spec a FIFO", list(cli("sweep", "", {"--spec": "{fifo}"}, ()).argv), ("spec.yml",),
         _fifo("spec.yml")),
        ("sweep --spec /dev/zero", list(cli("sweep", "", {"--spec": "/dev/zero"}, ()).argv),
         ("/dev/zero",), None),
        ("leaderboard --add a FIFO", ["leaderboard", "--add", "{fifo}", "--agent", "x", "--entries",
         "{sb}/E", "--out", "{sb}/lb.md"], ("r.json", "FIFO"), _fifo("r.json")),
    ]  # fmt: skip
    return [_case(s, n, a, names, setup=st) for n, a, names, st in rows]


# ----------------------------------------------------------------------------- score
def _raising_policy(sb: Path) -> Mapping[str, str]:
    (sb / "kpol.py").write_text('def act(obs):\n    raise KeyError("boom")\n')
    return {"kpol": str(sb / "kpol.py")}


def score_cases() -> list[Case]:
    """A user policy that raises: one line naming it and its exception, not a traceback."""
    argv = ["score", "{kpol}:act", "--tier", "calm", "--episodes", "1"]
    names = ("kpol.py:act", "KeyError", "boom")
    return [_case("score", "a policy that raises KeyError", argv, names, setup=_raising_policy)]


# ----------------------------------------------------------------------------- OSError kinds
def os_error_cases(fixtures: Path) -> list[Case]:
    s = "oserror"
    ev = lambda over: list(cli("evaluate", "", over, ()).argv)  # noqa: E731
    plan = lambda over: list(cli("plan", "", over, ()).argv)  # noqa: E731
    train = lambda over: list(cli("train", "", over, ()).argv)  # noqa: E731
    demo = lambda over: list(cli("demo", "", over, ()).argv)  # noqa: E731
    long = "{sb}/" + LONG
    rows: list[tuple[str, list[str], tuple[str, ...], Setup | None]] = [
        ("plan --out too long", plan({"--out": long}), TOO_LONG, None),
        ("train --runs-dir too long", train({"--runs-dir": long}), TOO_LONG, None),
        ("train --hyperparams too long", train({"--hyperparams": long + ".yml"}), TOO_LONG, None),
        ("demo --out too long", demo({"--out": long + ".png"}), TOO_LONG, None),
        ("figures: a report path too long", ["figures", long], TOO_LONG, None),
        ("aggregate --table too long", ["aggregate", "--table", long + ".csv", "--out", "{sb}/agg"], TOO_LONG, None),
        ("evaluate --missions-dir too long", ev({"--missions-dir": long}), TOO_LONG + ("--missions-dir",), None),
        ("evaluate --agents too long", ev({"--agents": long + ".zip"}), TOO_LONG, None),
        ("train --hyperparams a symlink loop", train({"--hyperparams": "{loop}"}), ("loop.yml",), _loop),
        ("aggregate --table a symlink loop", ["aggregate", "--table", "{loop}", "--out", "{sb}/agg"], ("loop.yml",), _loop),
        ("figures: a report below a file", ["figures", "{file}/report"], ("afile.txt",), _file),
        ("train --hyperparams below a file", train({"--hyperparams": "{file}/h.yml"}), ("afile.txt",), _file),
        ("aggregate --table below a file", ["aggregate", "--table", "{file}/t.csv", "--out", "{sb}/agg"], ("afile.txt",), _file),
        ("train --resume a folder", train({"--resume": "{empty}"}), ("empty", "--resume", "resume"), _dirs),
    ]  # fmt: skip
    out = [_case(s, n, a, names, setup=st) for n, a, names, st in rows]
    env = (("AUV_GYM_CACHE", "{sb}/" + LONG),)  # documented: solved, not cached, and said so
    out.append(_case(s, "AUV_GYM_CACHE too long (evaluate)", ev({}), (), ACCEPT, env=env))
    big = ("File too large", "EFBIG")
    force = [*ev({"--out": "{report}"}), "--force", "--quiet"]
    out.append(_case(s, "evaluate --force under a 2 kB file-size limit (old report kept)", force,
                     big, setup=_report_with(fixtures), fsize=2048))  # fmt: skip
    out.append(_case(s, "aggregate --force under a 600 B file-size limit (old aggregate kept)",
                     ["aggregate", "--table", "{good_csv}", "--out", "{agg}", "--force", *_AGG_OK],
                     big, setup=_with(_tables, _agg_out, _mpl), env=(("MPLCONFIGDIR", "{mpl}"),),
                     fsize=600))  # fmt: skip
    out.append(_case(s, "plan under a 200 B file-size limit", plan({"--out": "{pm}"}), big,
                     setup=_plan_dir, fsize=200))  # fmt: skip
    out.append(_case(s, "plan under a 0 B file-size limit (the lock file is named)",
                     plan({"--out": "{pm}"}), ("manifest.json.lock",), setup=_plan_dir,
                     fsize=0))  # fmt: skip
    return out


__all__ = ["BASE", "aggregate_cases", "os_error_cases", "score_cases", "special_file_cases"]
