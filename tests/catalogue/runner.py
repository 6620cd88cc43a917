"""Running one catalogue case: a library call, or an ``auv-gym`` call in this process
(``baselines.cli.main(argv)``) or in a subprocess, each in its own sandbox folder.

In this process a call gets what a fresh process would: its own working folder and
environment variables (``AUV_GYM_DEBUG`` unset, its own ``AUV_GYM_CACHE``), Python's
default warning filters (a warning is a line on stderr, as it would be there), the
exit status from ``SystemExit`` (an uncaught exception is a traceback and status 1);
the working folder, ``os.environ`` and torch's thread count are put back afterwards.
A subprocess call runs against a copy of the package in a temporary folder, so that a
defect can never write into the shipped ``baselines/missions`` or ``baselines/models``.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import sys
import traceback
import warnings
from collections.abc import Iterator, Mapping
from pathlib import Path

from catalogue.core import REPO, Case, Proc, run_proc, tree_diff, tree_state

#: What Python's warning filters are in a fresh process (``python -m baselines.cli``).
_FRESH_FILTERS = (
    ("default", DeprecationWarning, "__main__"),
    ("ignore", DeprecationWarning, None),
    ("ignore", PendingDeprecationWarning, None),
    ("ignore", ImportWarning, None),
    ("ignore", ResourceWarning, None),
)
SHIPPED = (REPO / "baselines" / "missions", REPO / "baselines" / "models")


def fill(text: str, values: Mapping[str, str]) -> str:
    for k, v in values.items():
        text = text.replace("{" + k + "}", v)
    return text


def shipped_state() -> list[dict[str, str]]:
    return [tree_state(d) for d in SHIPPED]


def shipped_diff(before: list[dict[str, str]]) -> list[str]:
    return [c for b, d in zip(before, SHIPPED, strict=True) for c in tree_diff(b, tree_state(d))]


@contextlib.contextmanager
def isolated(cwd: Path, env: Mapping[str, str | None]) -> Iterator[None]:
    """Run in ``cwd`` with ``env`` set (``None``: unset); put everything back after."""
    saved_env, saved_cwd = dict(os.environ), os.getcwd()
    torch = sys.modules.get("torch")
    threads = torch.get_num_threads() if torch is not None else None
    try:
        for k, v in env.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        os.chdir(cwd)
        yield
    finally:
        os.chdir(saved_cwd)
        os.environ.clear()
        os.environ.update(saved_env)
        torch = sys.modules.get("torch")
        if torch is not None and threads is not None:
            torch.set_num_threads(threads)


def call_main(argv: list[str]) -> tuple[int, str]:
    """``baselines.cli.main(argv)``: its exit status and what it wrote to stderr."""
    from baselines.cli import main

    err = io.StringIO()
    with (
        contextlib.redirect_stderr(err),
        contextlib.redirect_stdout(io.StringIO()),
        warnings.catch_warnings(record=True) as caught,
    ):
        warnings.resetwarnings()
        for action, category, module in _FRESH_FILTERS:
            warnings.filterwarnings(action, category=category, module=module or "")  # type: ignore[arg-type]
        try:
            main(argv)
            rc = 0
        except SystemExit as exc:
            if exc.code is None or isinstance(exc.code, int):
                rc = exc.code or 0
            else:
                print(exc.code, file=sys.stderr)
                rc = 1
        except Exception:
            traceback.print_exc(file=err)
            rc = 1
    text = "".join(
        warnings.formatwarning(w.message, w.category, w.filename, w.lineno) for w in caught
    )
    return rc, text + err.getvalue()


def cli_env(case: Case, work: Path, sb: Path, values: Mapping[str, str]) -> dict[str, str | None]:
    """The environment of one CLI call (the cache is ``solve``'s output: in the sandbox)."""
    cache = sb / "cache" if case.area == "cli-solve" else work / "cache"
    env: dict[str, str | None] = {
        "AUV_GYM_DEBUG": None,
        "AUV_GYM_CACHE": str(cache),
        "MPLCONFIGDIR": str(work / "mpl"),
    }
    env.update((k, fill(v, values)) for k, v in case.env)
    return env


def sandbox(case: Case, root: Path, pkg: Path) -> tuple[Path, dict[str, str]]:
    """A fresh, empty folder for ``case`` and its placeholder values (after its setup)."""
    slug = "".join(c if c.isalnum() else "_" for c in f"{case.area}_{case.name}")[:60]
    sb = root / "sandbox" / slug
    n = 0
    while sb.exists():
        n += 1
        sb = root / "sandbox" / f"{slug}_{n}"
    sb.mkdir(parents=True)
    values = {"sb": str(sb), "pkg": str(pkg)}
    if case.setup is not None:
        values.update(case.setup(sb))
    return sb, values


def run_in_process(case: Case, work: Path) -> Proc:
    """One CLI case through ``baselines.cli.main`` in this process."""
    sb, values = sandbox(case, work, REPO / "baselines")
    argv = [fill(a, values) for a in case.argv]
    before, ship0 = tree_state(sb), shipped_state()
    with isolated(sb, cli_env(case, work, sb, values)):
        rc, err = call_main(argv)
    return Proc(rc, err, tree_diff(before, tree_state(sb)), shipped_diff(ship0))


class PackageCopy:
    """A copy of ``auv_gym`` and ``baselines`` under ``work`` for subprocess calls."""

    def __init__(self, work: Path) -> None:
        self.work = work
        self.copy = work / "pkg"
        if not self.copy.exists():
            for name in ("auv_gym", "baselines"):
                shutil.copytree(REPO / name, self.copy / name,
                                ignore=shutil.ignore_patterns("*.egg-info", "__pycache__"))  # fmt: skip
        self.pkg = self.copy / "baselines"

    def run(self, case: Case) -> Proc:
        sb, values = sandbox(case, self.work, self.pkg)
        argv = [sys.executable, "-m", "baselines.cli", *(fill(a, values) for a in case.argv)]
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
        for k, v in cli_env(case, self.work, sb, values).items():
            if v is None:
                env.pop(k, None)
            else:
                env[k] = v
        env.update(PYTHONPATH=str(self.copy), PYTHONDONTWRITEBYTECODE="1", OMP_NUM_THREADS="1",
                   MKL_NUM_THREADS="1")  # fmt: skip
        ship0 = shipped_state()
        proc = run_proc(case, argv, sb, env, self.pkg)
        return Proc(proc.rc, proc.stderr, proc.written, proc.shipped + shipped_diff(ship0))


def make_fixtures(root: Path, work: Path) -> Path:
    """The shared CLI fixtures under ``root`` (missions folders, a checkpoint, and a valid
    report written by ``auv-gym evaluate`` itself, caching under ``work``); returns ``root``."""
    from catalogue.cli_cases import BASE
    from catalogue.cli_train import write_fixture_files

    root.mkdir(parents=True, exist_ok=True)
    write_fixture_files(root, REPO / "baselines")
    argv = ["evaluate", *(a.replace("{sb}", str(root)) for a in BASE["evaluate"])]
    with isolated(root, {"AUV_GYM_DEBUG": None, "AUV_GYM_CACHE": str(work / "cache")}):
        rc, err = call_main(argv)
    if rc != 0:
        raise RuntimeError(f"the fixture report failed (exit {rc}): {err[-2000:]}")
    return root
