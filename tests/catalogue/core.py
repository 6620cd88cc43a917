"""The catalogue's building blocks: a :class:`Case`, the classes of outcome, and the
classification of one in-process call or one ``auv-gym`` subprocess.

Classes (the README's reliability figures count them):

- ``clear`` -- a bad input refused with a documented exception (``ValueError`` /
  ``TypeError``, or the ``OSError`` a loader documents for a missing file) whose message
  names the field, file or argument; for the CLI: exit status 2, exactly one line on
  stderr naming the argument, no traceback, nothing written.
- ``accepted-ok`` -- an input that is valid by the docs and works as documented.
- ``unclear`` -- refused with the right type (or exit 2 and one line), but the message
  names none of the case's names.
- ``defect`` -- a traceback or another exception type, a bad input accepted silently, a
  valid one refused, a wrong result, an env changed by a failed reset, a file written, a
  NaN in an observation, a ``RuntimeWarning`` from an accepted input.
"""

from __future__ import annotations

import hashlib
import os
import stat
import subprocess
import time
import traceback
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: The repository root (the package folders ``auv_gym`` and ``baselines`` are below it).
REPO = Path(__file__).resolve().parents[2]
CLEAR, OK, UNCLEAR, DEFECT = "clear", "accepted-ok", "unclear", "defect"
CLASSES = (CLEAR, OK, UNCLEAR, DEFECT)
REFUSE, ACCEPT, EITHER = "refuse", "accept", "either"


class Wrong(Exception):
    """Raised by a case's own check: a silent wrong result (or a changed env)."""


@dataclass(frozen=True)
class Case:
    """One input. In-process (``run``) or a CLI call (``argv``, with ``{name}``
    placeholders filled from ``setup(sandbox)``).

    ``expect``: ``"refuse"`` (a bad input), ``"accept"`` (valid by the docs), ``"either"``
    (both are documented answers). ``names``: strings one of which a refusal's message
    must contain (case-insensitive). ``errors``: the exception types a refusal may use.
    """

    area: str
    name: str
    expect: str
    names: tuple[str, ...] = ()
    run: Callable[[], Any] | None = None
    argv: tuple[str, ...] = ()
    setup: Callable[[Path], Mapping[str, str]] | None = None
    errors: tuple[type[BaseException], ...] = (ValueError, TypeError)
    timeout: float = 90.0
    #: CLI only: environment variables set for the call (``{name}`` placeholders filled),
    #: and a file-size limit in bytes (``RLIMIT_FSIZE``: writes past it fail with EFBIG).
    env: tuple[tuple[str, str], ...] = ()
    fsize: int | None = None


@dataclass
class Result:
    area: str
    name: str
    expect: str
    cls: str
    detail: str
    seconds: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)


def _names_in(message: str, names: tuple[str, ...]) -> bool:
    low = message.lower()
    return not names or any(n.lower() in low for n in names)


def _where(exc: BaseException) -> str:
    frames = traceback.extract_tb(exc.__traceback__)
    if not frames:
        return ""
    f = frames[-1]
    return f" at {Path(f.filename).name}:{f.lineno}"


def short(text: str, n: int = 300) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= n else text[: n - 3] + "..."


def classify_refusal(case: Case, exc: BaseException) -> tuple[str, str]:
    """The class of a documented exception raised by ``case``."""
    msg = f"{type(exc).__name__}: {short(str(exc))}"
    if case.expect == ACCEPT:
        return DEFECT, f"valid input refused: {msg}"
    if _names_in(str(exc), case.names):
        return CLEAR, msg
    return UNCLEAR, f"names none of {list(case.names)}: {msg}"


def classify_call(case: Case) -> tuple[str, str]:
    """Run ``case.run()`` and classify what happened (see the module docstring)."""
    assert case.run is not None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            case.run()
        except Wrong as exc:
            return DEFECT, f"wrong result: {short(str(exc))}"
        except case.errors as exc:
            return classify_refusal(case, exc)
        except Exception as exc:  # any other type is a defect
            return DEFECT, f"{type(exc).__name__}: {short(str(exc))}{_where(exc)}"
    runtime = [w for w in caught if issubclass(w.category, RuntimeWarning)]
    if case.expect == REFUSE:
        return DEFECT, "bad input accepted silently"
    if runtime:
        return DEFECT, f"RuntimeWarning: {short(str(runtime[0].message))}"
    return OK, "works as documented"


# -------------------------------------------------------------------- CLI calls
def tree_state(root: Path) -> dict[str, str]:
    """Every file and folder under ``root``: relative path -> ``dir`` or a SHA-256."""
    out: dict[str, str] = {}
    if not root.exists():
        return out
    for dirpath, dirnames, filenames in os.walk(root):
        rel = Path(dirpath).relative_to(root)
        dirnames[:] = [d for d in dirnames if d != "__pycache__"]
        for d in dirnames:
            out[str(rel / d)] = "dir"
        for f in filenames:
            p = Path(dirpath) / f
            try:  # a FIFO or socket fixture is never opened
                mode = p.stat().st_mode
            except OSError:
                mode = p.lstat().st_mode
            out[str(rel / f)] = (hashlib.sha256(p.read_bytes()).hexdigest()
                                 if stat.S_ISREG(mode) else f"special {mode:o}")  # fmt: skip
    return out


def tree_diff(before: Mapping[str, str], after: Mapping[str, str]) -> list[str]:
    """Paths added, removed or changed between two :func:`tree_state` snapshots."""
    added = sorted(set(after) - set(before))
    gone = sorted(set(before) - set(after))
    changed = sorted(k for k in set(before) & set(after) if before[k] != after[k])
    return [f"+{k}" for k in added] + [f"-{k}" for k in gone] + [f"~{k}" for k in changed]


@dataclass(frozen=True)
class Proc:
    """What one CLI call did."""

    rc: int | None  # None: timed out
    stderr: str
    written: list[str]
    shipped: list[str]


def classify_proc(case: Case, proc: Proc) -> tuple[str, str]:
    """The class of a CLI call (see the module docstring)."""
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    last = short(lines[-1]) if lines else ""
    if proc.shipped:
        return DEFECT, f"shipped data changed: {proc.shipped[:4]}"
    if proc.rc is None:
        return DEFECT, f"still running after {case.timeout:.0f} s (bad input not refused)"
    if proc.rc == 0:
        if case.expect == REFUSE:
            wrote = f", wrote {proc.written[:4]}" if proc.written else ""
            return DEFECT, f"exit 0: bad input accepted{wrote}"
        return OK, "exit 0"
    if "Traceback" in proc.stderr:
        return DEFECT, f"exit {proc.rc}, traceback: {last}"
    if proc.written:
        return DEFECT, f"exit {proc.rc}, wrote {proc.written[:4]}; stderr: {last}"
    if case.expect == ACCEPT:
        return DEFECT, f"valid input refused: exit {proc.rc}: {last}"
    if proc.rc != 2:
        return DEFECT, f"exit {proc.rc} (expected 2): {last}"
    if len(lines) != 1:
        return DEFECT, f"exit 2 but {len(lines)} lines on stderr: {short(' | '.join(lines), 400)}"
    if not _names_in(lines[0], case.names):
        return UNCLEAR, f"names none of {list(case.names)}: {last}"
    return CLEAR, last


def run_proc(case: Case, argv: list[str], cwd: Path, env: Mapping[str, str], shipped: Path) -> Proc:
    """Run one CLI call in ``cwd``; snapshot ``cwd`` and the shipped folders around it."""
    before, ship0 = tree_state(cwd), tree_state(shipped)
    limit = case.fsize

    def preexec() -> None:  # in the child: writes past the limit fail with EFBIG
        import resource

        if limit is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    try:
        cp = subprocess.run(
            argv,
            cwd=cwd,
            env=dict(env),
            preexec_fn=preexec if limit is not None else None,
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
            timeout=case.timeout,
            check=False,
        )
        rc: int | None = cp.returncode
        err = cp.stderr
    except subprocess.TimeoutExpired as exc:
        rc, err = None, exc.stderr.decode() if isinstance(exc.stderr, bytes) else ""
    written = tree_diff(before, tree_state(cwd))
    return Proc(rc, err, written, tree_diff(ship0, tree_state(shipped)))


def timed(fn: Callable[[], tuple[str, str]]) -> tuple[str, str, float]:
    t0 = time.perf_counter()
    cls, detail = fn()
    return cls, detail, time.perf_counter() - t0
