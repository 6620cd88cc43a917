"""Argument checks shared by every config, environment and entry point.

Each ``check_*`` raises ``ValueError`` naming the field and the allowed range (or set), and
returns the value coerced to a plain Python type, so a frozen config can store what the
check returns: ``np.float32(0.02)`` becomes ``0.019999999552965164`` (its exact value),
``np.int64(3)`` becomes ``3``. Numbers are Python ``int``/``float`` and every real NumPy
scalar (``np.integer``, ``np.floating``, and 0-d arrays of those kinds); ``bool`` and
``np.bool_`` are refused where a number is expected, strings always.

:func:`as_real` and :func:`as_int` are the one numeric coercion every check uses;
:func:`as_real_array` applies the same rule to arrays.
"""

from __future__ import annotations

import importlib
import math
import numbers
import os
from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np

__all__ = [
    "NOT_NUMBERS",
    "as_int",
    "as_real",
    "as_real_array",
    "check_bool",
    "check_choice",
    "check_int",
    "check_memory",
    "check_range",
    "describe",
    "missing_extra",
    "require_extra",
]


def describe(value: Any) -> str:
    """``repr`` of ``value``, shortened to 80 characters (for error messages)."""
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _is_bool(value: Any) -> bool:
    return isinstance(value, (bool, np.bool_)) or (
        isinstance(value, np.ndarray) and value.dtype.kind == "b"
    )


def as_real(name: str, value: Any) -> float:
    """``value`` as a Python float if it is a real number (not a bool), else ``ValueError``.

    Accepts ``int``, ``float``, any ``numbers.Real`` (NumPy integer and floating scalars
    included) and 0-d NumPy arrays of integer or floating dtype. The float may be
    non-finite; :func:`check_range` refuses that.
    """
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value[()]
    if _is_bool(value) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number; got {describe(value)}")
    try:
        return float(value)
    except (OverflowError, TypeError, ValueError) as exc:  # e.g. a huge Fraction
        raise ValueError(f"{name} must be a real number; got {describe(value)}") from exc


#: Types that are never numbers, nor sequences of numbers, though NumPy would read them.
NOT_NUMBERS: tuple[type, ...] = (str, bytes, bytearray, memoryview)


def as_real_array(name: str, value: Any, what: str = "an array of real numbers") -> np.ndarray:
    """``value`` as a float64 array if every element is a real number by the rule of
    :func:`as_real`, else ``ValueError`` ``"{name} must be {what}; got ..."``.

    The one array coercion of the package (actions, missions, observations): NumPy arrays
    of integer or floating dtype are cast (``longdouble`` rounded to float64; beyond its
    range the value becomes +-inf, for the caller's finite check, without a warning; a
    float64 array is returned as it is); an object array is read element by element with
    :func:`as_real`; other array-likes go through ``np.asarray`` first. Refused: ``None``,
    ``str``, ``bytes``, ``bytearray``, ``memoryview``, bools and bool arrays, complex
    numbers, and object arrays holding anything but real numbers.
    """
    arr = value
    if not isinstance(arr, np.ndarray):
        arr = None
        if value is not None and not isinstance(value, NOT_NUMBERS) and not _is_bool(value):
            try:
                arr = np.asarray(value)
            except (TypeError, ValueError, OverflowError):
                arr = None
    if arr is not None and arr.dtype.kind in "iuf":
        if arr.dtype == np.float64:
            return arr
        with np.errstate(over="ignore"):
            return arr.astype(np.float64)
    if arr is not None and arr.dtype.kind == "O":
        try:
            items = [as_real(name, v) for v in arr.ravel().tolist()]
        except ValueError:
            pass
        else:
            return np.array(items, dtype=np.float64).reshape(arr.shape)
    raise ValueError(f"{name} must be {what}; got {describe(value)}")


def as_int(name: str, value: Any) -> int:
    """``value`` as a Python int if it is an integer (Python or NumPy, not a bool).

    Floats are refused even when integral (``3.0``): a count or a seed given as a float is
    more often a mistake than not.
    """
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iu":
        value = value[()]
    if _is_bool(value) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an integer; got {describe(value)}")
    return int(value)


def _interval(
    lo: float | None,
    hi: float | None,
    lo_open: bool,
    hi_open: bool,
    lo_label: str | None = None,
    hi_label: str | None = None,
) -> str:
    left = "-inf" if lo is None else f"{lo}"
    right = "inf" if hi is None else f"{hi}"
    if lo_label is not None:
        left = f"{lo_label} = {left}"
    if hi_label is not None:
        right = f"{hi_label} = {right}"
    lb = "(" if (lo_open or lo is None) else "["
    rb = ")" if (hi_open or hi is None) else "]"
    return f"{lb}{left}, {right}{rb}"


def check_range(
    name: str,
    value: Any,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    lo_label: str | None = None,
    hi_label: str | None = None,
) -> float:
    """A finite real number in ``[lo, hi]`` (ends open on request, ``None`` = unbounded).

    Returns it as a Python float; raises ``ValueError`` naming ``name`` and the interval.
    ``lo_label`` / ``hi_label`` name a bound set by another field (``"delta"``), so the
    message names both fields.
    """
    try:
        x = as_real(name, value)
    except ValueError:
        x = math.nan
    ok = math.isfinite(x)
    if ok and lo is not None:
        ok = x > lo if lo_open else x >= lo
    if ok and hi is not None:
        ok = x < hi if hi_open else x <= hi
    if not ok:
        raise ValueError(
            f"{name} must be a finite number in "
            f"{_interval(lo, hi, lo_open, hi_open, lo_label, hi_label)}; "
            f"got {describe(value)}"
        )
    return x


def check_int(name: str, value: Any, lo: int, hi: int | None = None, *, even: bool = False) -> int:
    """An integer (Python or NumPy, not a bool or a float) in ``[lo, hi]``; even on request.

    Returns it as a Python int; raises ``ValueError`` naming ``name`` and the range.
    """
    try:
        k: int | None = as_int(name, value)
    except ValueError:
        k = None
    if k is None or k < lo or (hi is not None and k > hi) or (even and k % 2):
        rng = f"[{lo}, {hi}]" if hi is not None else f">= {lo}"
        kind = "an even integer" if even else "an integer"
        raise ValueError(f"{name} must be {kind} {rng}; got {describe(value)}")
    return k


def check_choice(name: str, value: Any, choices: Sequence[str]) -> str:
    """One of the strings ``choices`` (returned as a plain ``str``)."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {tuple(choices)}; got {describe(value)}")
    return str(value)


def check_bool(name: str, value: Any) -> bool:
    """A ``bool`` or ``np.bool_`` (returned as a plain ``bool``); ``0``/``1`` are refused."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be a bool; got {describe(value)}")
    return bool(value)


#: Values of an environment variable that turn a flag on (case and spaces ignored).
TRUE_STRINGS = ("1", "true", "yes", "on")


def env_flag(name: str) -> bool:
    """Whether the environment variable ``name`` is set to a true value (``1``, ``true``,
    ``yes``, ``on``); unset, empty, ``0``, ``false``, ``no``, ``off`` and anything else
    are false (``AUV_GYM_DEBUG=0`` must not turn debugging on)."""
    return os.environ.get(name, "").strip().lower() in TRUE_STRINGS


def check_memory(name: str, nbytes: float, cap: float, what: str) -> None:
    """Refuse an allocation of ``nbytes`` above ``cap`` before it is attempted.

    ``name`` names the fields that set the size, ``what`` the formula, e.g.
    ``check_memory("current_grid_size, current_bank_size", b, cap, "B (n + 1)^2 x 8 bytes")``.
    """
    if nbytes > cap:
        raise ValueError(
            f"{name} ask for {nbytes / 2**30:.3g} GiB ({what}); the limit is {cap / 2**30:.3g} GiB"
        )


def missing_extra(module: str, extra: str, purpose: str, exc: ImportError) -> ImportError:
    """The ``ImportError`` for ``module`` (needed for ``purpose``) failing to import with
    ``exc``: it names the install extra that brings it, e.g. ``rendering needs matplotlib:
    pip install "auv_gym[plot]"``."""
    top = module.split(".")[0]
    return ImportError(
        f'{purpose} needs {top}: pip install "auv_gym[{extra}]" (import failed: {exc})'
    )


def require_extra(module: str, extra: str, purpose: str) -> ModuleType:
    """Import ``module`` (dotted) for ``purpose``, or raise :func:`missing_extra`'s error.

    The core install (gymnasium, numpy, scipy) runs the env, the HJB solver, the planner
    and the benchmark suite; everything heavier is optional and imported through this (or
    under ``try``/``except ImportError`` raising :func:`missing_extra`).
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise missing_extra(module, extra, purpose, exc) from exc
