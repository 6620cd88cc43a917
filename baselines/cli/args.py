"""Argument types, output-path checks and the one-line error of ``auv-gym``.

A user error is any of :data:`USER_ERRORS`; ``main`` prints it as one line
``auv-gym <command>: error: <message>`` and exits with status 2 (argparse's own errors
look the same, see :class:`ArgumentParser`).
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import math
import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

#: The installed package folder: shipped data lives under it.
PACKAGE_DIR = Path(__file__).resolve().parent.parent
#: The shipped hyperparameter file (the default of ``auv-gym train --hyperparams``).
HYPERPARAMS_FILE = PACKAGE_DIR / "hyperparams" / "ppo.yml"


class UsageError(Exception):
    """A mistake in the command line or in a file it names (one line, exit status 2)."""


#: Exceptions that mean "the user's input or the system refused", reported in one line
#: with exit 2: a :class:`UsageError`, a ``ValueError`` (bad input, a damaged file) and
#: every ``OSError`` (a missing or unreadable path, a path too long, a read-only or full
#: disk, a file-size limit, a folder locked by another command), named with its path.
USER_ERRORS: tuple[type[BaseException], ...] = (UsageError, ValueError, OSError)


# ------------------------------------------------------------------ argument types
def _int_at_least(lo: int, kind: str) -> Any:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer >= {lo}; got {text!r}") from None
        if value < lo:
            raise argparse.ArgumentTypeError(f"must be an integer >= {lo}; got {text!r}")
        return value

    parse.__name__ = kind
    return parse


def _float_above(lo: float, strict: bool, kind: str) -> Any:
    bound = f"> {lo:g}" if strict else f">= {lo:g}"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number {bound}; got {text!r}") from None
        if not math.isfinite(value) or value < lo or (strict and value == lo):
            raise argparse.ArgumentTypeError(f"must be a finite number {bound}; got {text!r}")
        return value

    parse.__name__ = kind
    return parse


#: ``type=`` functions for argparse: an integer >= 1, >= 0; a finite float > 0, >= 0.
positive_int = _int_at_least(1, "positive_int")
nonneg_int = _int_at_least(0, "nonneg_int")
positive_float = _float_above(0.0, True, "positive_float")
nonneg_float = _float_above(0.0, False, "nonneg_float")


class LazyChoices(Sequence[str]):
    """``module.name`` (a tuple of names) as argparse ``choices``, imported on first use,
    so that building the parser imports no library module."""

    def __init__(self, module: str, name: str) -> None:
        self._where = (module, name)
        self._items: tuple[str, ...] | None = None

    def _load(self) -> tuple[str, ...]:
        if self._items is None:
            import importlib

            self._items = tuple(getattr(importlib.import_module(self._where[0]), self._where[1]))
        return self._items

    def __getitem__(self, index: Any) -> Any:
        return self._load()[index]

    def __len__(self) -> int:
        return len(self._load())


def _first_existing(path: Path) -> Path:
    p = path.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_out_dir(
    path: str | os.PathLike[str], flag: str = "--out", *, shipped_ok: bool = False
) -> Path:
    """``path`` as an output folder: an existing folder, or one that can be created, and
    not in the installed package (shipped data) unless ``shipped_ok``."""
    p = Path(path)
    if str(path) == "":
        raise UsageError(f"{flag} must name a folder; got ''")
    if not shipped_ok and in_package(p):
        raise UsageError(f"{flag} {str(path)!r} is inside the installed package; write elsewhere")
    base = _first_existing(p)
    if not base.is_dir():
        raise UsageError(f"{flag} {str(path)!r}: {base} exists and is not a folder")
    if not os.access(base, os.W_OK):
        raise UsageError(f"{flag} {str(path)!r}: {base} is not writable")
    _check_name_lengths(p, base)
    return p


def _check_name_lengths(path: Path, base: Path) -> None:
    """The folders still to be made below ``base`` must have names the file system takes
    (else ``ENAMETOOLONG`` now, before any of them is created)."""
    try:
        limit = os.pathconf(base, "PC_NAME_MAX")
    except (OSError, ValueError):
        return
    for part in path.absolute().relative_to(base).parts:
        if len(os.fsencode(part)) > limit:
            raise OSError(errno.ENAMETOOLONG, os.strerror(errno.ENAMETOOLONG), str(path))


def check_out_file(path: str | os.PathLike[str], suffix: str, flag: str = "--out") -> Path:
    """``path`` as an output file with ``suffix``: not a folder, its folder creatable."""
    p = Path(path)
    if p.suffix.lower() != suffix:
        raise UsageError(f"{flag} must be a {suffix} file; got {str(path)!r}")
    if p.is_dir():
        raise UsageError(f"{flag} {str(path)!r} is a folder; give a {suffix} file name")
    check_out_dir(p.parent, flag)
    return p


@contextlib.contextmanager
def claim(path: str | os.PathLike[str], what: str) -> Iterator[None]:
    """Hold the exclusive lock of ``path`` (:func:`auv_gym.files.exclusive_lock`) for the
    block; if another command holds it, a :class:`UsageError` naming ``what`` at once."""
    from auv_gym.files import LockedError, exclusive_lock

    stack = contextlib.ExitStack()
    try:
        stack.enter_context(exclusive_lock(path, wait=False))
    except LockedError as exc:
        raise UsageError(
            f"{what}: another auv-gym command is writing there ({exc.holder}; lock file "
            f"{exc.lock}); wait for it to finish or choose another"
        ) from None
    with stack:
        yield


def check_new_file(path: str, force: bool, suffix: str, flag: str = "--out") -> Path:
    """``flag`` as a new ``suffix`` file: an existing one is refused unless ``force``."""
    out = check_out_file(path, suffix, flag)
    if out.exists() and not force:
        raise UsageError(f"{flag} {path!r} already exists; pass --force to replace it")
    return out


@contextlib.contextmanager
def claim_new_file(path: str, force: bool, suffix: str, flag: str = "--out") -> Iterator[Path]:
    """:func:`check_new_file`, then hold its :func:`claim` for the block (the write goes
    inside), checking again under the lock: of two commands given one new file, one
    writes it and the other is refused in one line (not silently replaced)."""
    check_new_file(path, force, suffix, flag)  # at once, before any long work
    with claim(path, f"{flag} {path!r}"):
        yield check_new_file(path, force, suffix, flag)  # again: one may have just written it


def set_torch_threads(n: int) -> None:
    """Small MLP forward passes are fastest on one thread (and the machine is shared)."""
    import torch

    torch.set_num_threads(max(1, n))


def in_package(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` lies in the installed package folder (shipped data)."""
    return Path(path).resolve().is_relative_to(PACKAGE_DIR)


class ArgumentParser(argparse.ArgumentParser):
    """argparse with a one-line error (``<prog>: error: <message>``, exit status 2)."""

    def error(self, message: str) -> Any:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def os_reason(exc: OSError) -> str:
    """``<path>: <OS reason> [<ERRNO>]`` of an ``OSError`` that carries its errno and
    path (both paths of a rename); else its own message."""
    if exc.strerror is None or exc.errno is None:
        return str(exc)
    code = errno.errorcode.get(exc.errno, str(exc.errno))
    paths = [os.fsdecode(p) for p in (exc.filename, exc.filename2) if p is not None]
    where = " -> ".join(paths) + ": " if paths else ""
    return f"{where}{exc.strerror} [{code}]"


def one_line(exc: BaseException) -> str:
    """The message of a user error on one line (an ``OSError``: :func:`os_reason`)."""
    text = os_reason(exc) if isinstance(exc, OSError) else str(exc)
    text = " ".join(text.split())
    return text or type(exc).__name__
