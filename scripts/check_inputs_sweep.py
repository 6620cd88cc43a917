"""Catalogue, CLI: ``auv-gym sweep`` with bad arguments and bad sweep files.

The valid base call runs one trivial task (``json:dumps``) on a one-process pool, so a
bad argument that slips through shows up as a quick exit 0. A refusal must leave the
sandbox untouched: no output folder, no ``.sweep.lock``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

from check_inputs_cli import cli
from check_inputs_core import ACCEPT, REFUSE, Case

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
        ("--spec missing", {"--spec": "{sb}/missing.yml"}, ("spec", "missing.yml")),
        ("--spec a folder", {"--spec": "{sb}"}, ("spec",)),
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
    return out
