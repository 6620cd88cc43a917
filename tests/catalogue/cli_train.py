"""Catalogue, CLI: ``train``, ``figures`` and the top level, and the shared fixture files
(missions folders, a checkpoint)."""

from __future__ import annotations

import io
import json
import shutil
import zipfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from catalogue.cli_cases import Setup, _dirs, _file, cli
from catalogue.core import ACCEPT, EITHER, REFUSE, Case


def write_fixture_files(root: Path, pkg: Path) -> None:
    """Shared fixture files under ``root``: missions folders and a checkpoint (the report
    beside them is written by the CLI itself, :func:`catalogue.runner.make_fixtures`)."""
    shipped = sorted(p for p in (pkg / "missions").glob("*.json") if p.name != "manifest.json")
    bad, only, far = root / "bad_missions", root / "manifest_only", root / "far_missions"
    for d in (bad, only, far):
        d.mkdir(parents=True)
    raw = shipped[0].read_bytes()
    (bad / "sa_bad.json").write_bytes(raw[: len(raw) // 2])
    (only / "manifest.json").write_text('{"missions": []}')
    doc = json.loads(raw)
    doc.pop("sha256", None)
    doc["waypoints"] = [[1e15 + k, 1e15] for k in range(len(doc["waypoints"]))]
    (far / "sa_far.json").write_text(json.dumps(doc))
    ck = root / "ckpt"
    ck.mkdir()
    shutil.copy(pkg / "models" / "ppo_paper.zip", ck / "ppo_64_steps.zip")
    (ck / "ppo_vecnormalize_64_steps.pkl").write_bytes(b"\x80\x04 not a pickle at all")


# ----------------------------------------------------------------------------- train
def _copy(fixtures: Path, name: str) -> Setup:
    def setup(sb: Path) -> Mapping[str, str]:
        shutil.copytree(fixtures / name, sb / name)
        return {name: str(sb / name)}

    return setup


def _yaml(sb: Path) -> Mapping[str, str]:
    files = {
        "bad.yml": "paper: [unclosed\n", "list.yml": "- 1\n- 2\n", "other.yml": "other: {}\n",
        "empty.yml": "", "values.yml": "paper:\n  n_envs: -4\n  n_steps: -1\n  policy: MlpPolicy\n",
    }  # fmt: skip
    for name, text in files.items():
        (sb / name).write_text(text)
    return {n.split(".")[0] + "_yml": str(sb / n) for n in files}


def _existing_run(sb: Path) -> Mapping[str, str]:
    run = sb / "runs" / "ppo-paper-s0"
    run.mkdir(parents=True)
    (run / "model.zip").write_bytes(b"the old run's model")
    return {}


def train_cases(fixtures: Path) -> list[Case]:
    s = "train"
    ck = _copy(fixtures, "ckpt")
    bad: list[tuple[str, dict[str, str | None], tuple[str, ...], Setup | None]] = [
        ("--preset bogus", {"--preset": "bogus"}, ("bogus",), None),
        ("--hyperparams /nonexistent.yml", {"--hyperparams": "/nonexistent.yml"}, ("/nonexistent.yml",), None),
        ("--hyperparams unparsable YAML", {"--hyperparams": "{bad_yml}"}, ("bad.yml",), _yaml),
        ("--hyperparams a YAML list", {"--hyperparams": "{list_yml}"}, ("list.yml",), _yaml),
        ("--hyperparams an empty YAML", {"--hyperparams": "{empty_yml}"}, ("empty.yml",), _yaml),
        ("--hyperparams without the preset", {"--hyperparams": "{other_yml}"}, ("paper", "other.yml"), _yaml),
        ("--hyperparams bad values", {"--hyperparams": "{values_yml}"}, ("n_envs", "n_steps"), _yaml),
        ("--hyperparams a folder", {"--hyperparams": "{empty}"}, ("--hyperparams", "empty"), _dirs),
        ("--resume /nonexistent.zip", {"--resume": "/nonexistent.zip"}, ("/nonexistent.zip",), None),
        ("--resume a damaged zip", {"--resume": "{badzip}"}, ("bad.zip",), _dirs),
        ("--resume a text file", {"--resume": "{file}"}, ("afile.txt", "--resume"), _file),
        ("--resume with a corrupt vecnormalize.pkl", {"--resume": "{ckpt}/ppo_64_steps.zip"}, ("vecnormalize",), ck),
        ("--runs-dir a file", {"--runs-dir": "{file}"}, ("--runs-dir",), _file),
        ("--runs-dir ''", {"--runs-dir": ""}, ("--runs-dir",), None),
        ("--runs-dir in shipped models", {"--runs-dir": "{pkg}/models"}, ("--runs-dir",), None),
        ("--run-name ../escape", {"--run-name": "../escape"}, ("run_name", "--run-name"), None),
        ("--run-name a/b", {"--run-name": "a/b"}, ("run_name", "--run-name"), None),
        ("--run-name .", {"--run-name": "."}, ("run_name", "--run-name"), None),
        ("--run-name ' '", {"--run-name": " "}, ("run_name", "--run-name"), None),
        ("existing run without --force", {}, ("--force", "--resume"), _existing_run),
        ("--total-timesteps -1", {"--total-timesteps": "-1"}, ("--total-timesteps",), None),
        ("--total-timesteps x", {"--total-timesteps": "x"}, ("--total-timesteps",), None),
        ("--checkpoint-freq -1", {"--checkpoint-freq": "-1"}, ("--checkpoint-freq",), None),
        ("--eval-freq -1", {"--eval-freq": "-1"}, ("--eval-freq",), None),
        ("--n-eval-episodes 0", {"--n-eval-episodes": "0"}, ("--n-eval-episodes",), None),
        ("--eval-envs 0", {"--eval-envs": "0"}, ("--eval-envs",), None),
        ("--eval-envs 5000", {"--eval-envs": "5000"}, ("eval_envs", "eval-envs"), None),
        ("--torch-threads 0", {"--torch-threads": "0"}, ("--torch-threads",), None),
        ("--torch-threads 1000", {"--torch-threads": "1000"}, ("torch_threads", "torch-threads"), None),
        ("--seed -1", {"--seed": "-1"}, ("--seed",), None),
    ]  # fmt: skip
    out = [cli(s, n, o, names, setup=st) for n, o, names, st in bad]
    out.append(cli(s, "--ship-best without --ship", {}, ("ship",), extra=("--ship-best",)))
    out.append(
        cli(
            s,
            "--ship --ship-best --eval-freq 0",
            {},
            ("ship_best", "ship-best"),
            extra=("--ship", "--ship-best"),
        )
    )
    out.append(cli(s, "--ship --models-dir a file", {"--models-dir": "{file}"}, ("--models-dir", "models_dir"),
                   setup=_file, extra=("--ship",)))  # fmt: skip
    return out


# ----------------------------------------------------------------------------- figures
def _report(fixtures: Path, edit: str | None = None) -> Setup:
    def setup(sb: Path) -> Mapping[str, str]:
        dst = sb / "report"
        shutil.copytree(fixtures / "out", dst)
        if edit is not None:
            _EDITS[edit](dst)
        return {"report": str(dst)}

    return setup


def _summary(fn: object) -> object:
    def edit(d: Path) -> None:
        s = json.loads((d / "summary.json").read_text())
        out = fn(s)  # type: ignore[operator]
        (d / "summary.json").write_text(json.dumps(s if out is None else out))

    return edit


def _tracks(fn: object) -> object:
    def edit(d: Path) -> None:
        p = d / "trajectories.npz"
        p.write_bytes(fn(p.read_bytes()))  # type: ignore[operator]

    return edit


def _track_member(name: str, data: bytes) -> object:
    def edit(raw: bytes) -> bytes:
        with zipfile.ZipFile(io.BytesIO(raw)) as zf:
            members = {i.filename: zf.read(i) for i in zf.infolist()}
        members[name] = data
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
            for k, v in members.items():
                zf.writestr(k, v)
        return buf.getvalue()

    return edit


def _index_missing(raw: bytes) -> bytes:
    with np.load(io.BytesIO(raw)) as npz:
        data = {k: npz[k] for k in npz.files}
    index = json.loads(str(data["index_json"].item()))
    index["trajectories"].append(["HJB", "ghost", "nowhere"])
    data["index_json"] = np.array(json.dumps(index))
    buf = io.BytesIO()
    np.savez_compressed(buf, **data)  # type: ignore[arg-type]
    return buf.getvalue()


def _csv_cell(path: Path, column: str, value: str) -> None:
    import csv

    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    rows[0][column] = value
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def _write(name: str, text: str) -> object:
    return lambda d: (d / name).write_text(text)


def _flip_mid(raw: bytes) -> bytes:
    b = bytearray(raw)
    for k in range(8):
        b[len(b) // 3 + k] ^= 0xA5
    return bytes(b)


_EDITS: dict[str, object] = {
    "summary empty": _write("summary.json", ""), "summary not JSON": _write("summary.json", "{oops"),
    "summary null": _write("summary.json", "null"), "summary a list": _write("summary.json", "[]"),
    "summary {}": _write("summary.json", "{}"), "summary without agents": _summary(lambda s: s.pop("agents")),
    "summary base_config dt=-1": _summary(lambda s: s["base_config"].__setitem__("dt", -1)),
    "summary settings garbage": _summary(lambda s: s.__setitem__("settings", [{"bogus": 1}])),
    "summary a mission with no track": _summary(lambda s: s["missions"].__setitem__("ghost", [[0, 0], [1, 1]])),
    "episodes.csv empty": _write("episodes.csv", ""), "episodes.csv garbage": _write("episodes.csv", "a,b\n1,2\n"),
    "episodes.csv cost not a number": lambda d: _csv_cell(d / "episodes.csv", "cost", "x"),
    "trajectories truncated": _tracks(lambda r: r[: len(r) // 2]),
    "trajectories corrupt compressed data": _tracks(_flip_mid),
    "trajectories index_json not .npy": _tracks(_track_member("index_json.npy", b"not npy")),
    "trajectories non-.npy member": _tracks(_track_member("notes.txt", b"hi")),
    "trajectories index names a missing track": _tracks(_index_missing),
    "trajectories a text file": _write("trajectories.npz", "text"),
}  # fmt: skip


#: Damage that loses nothing the figures need: drawing them or refusing are both fine.
_HARMLESS = ("trajectories non-.npy member", "summary a mission with no track")


def figures_cases(fixtures: Path) -> list[Case]:
    s = "figures"
    out = [
        cli(
            s,
            n,
            {},
            ("report",),
            EITHER if n in _HARMLESS else REFUSE,
            _report(fixtures, n),
            ("{report}",),
        )
        for n in _EDITS
    ]
    out.append(cli(s, "report folder missing", {}, ("/nonexistent",), extra=("/nonexistent",)))
    out.append(cli(s, "report a file", {}, ("afile.txt",), setup=_file, extra=("{file}",)))
    out.append(cli(s, "report an empty folder", {}, ("empty",), setup=_dirs, extra=("{empty}",)))
    out.append(cli(s, "default report folder missing", {}, ("reports/evaluation",)))
    out.append(cli(s, "two reports", {}, ("unrecognized", "report"), extra=("a", "b")))
    out.append(cli(s, "valid report", {}, (), ACCEPT, setup=_report(fixtures), extra=("{report}",)))
    return out


def top_cases() -> list[Case]:
    mk = lambda name, argv, expect=REFUSE, names=(): Case("cli-top", name, expect, names, argv=argv)  # noqa: E731
    return [
        mk("no subcommand", (), names=("command", "required")), mk("bogus subcommand", ("bogus",), names=("bogus",)),
        mk("--help", ("--help",), ACCEPT), mk("evaluate --help", ("evaluate", "--help"), ACCEPT),
        mk("--version", ("--version",), ACCEPT),
    ]  # fmt: skip
