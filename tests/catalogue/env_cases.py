"""Catalogue, environments: actions and reset options of ``AUVWaypoint-v0``, single
(``gym.make``) and native vector (``gym.make_vec(..., vectorization_mode=
"vector_entry_point")``).

Every refused action or reset is followed by a twin check: the env and a twin that never
saw the bad input step on identically (same actions, then an unseeded reset and more
steps); any difference is a defect. Accepted inputs must give finite observations, and
out-of-range actions must act exactly as the clipped ones.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import gymnasium as gym
import numpy as np

import auv_gym  # noqa: F401  (registers AUVWaypoint-v0)
from catalogue.core import ACCEPT, EITHER, REFUSE, Case, Wrong

N = 3  # sub-environments of the vector env
CURRENTS = {"current_model": "gradient", "current_grid_size": 64, "current_bank_size": 2}
MISSION = [[0.0, 0.0], [1.0, 0.5], [1.5, 1.5]]
NAN = math.nan


def make_single(**kw: Any) -> Any:
    return gym.make("AUVWaypoint-v0", **kw)


def make_vector(**kw: Any) -> Any:
    return gym.make_vec("AUVWaypoint-v0", num_envs=N, vectorization_mode="vector_entry_point", **kw)


def _same(a: Any, b: Any) -> bool:
    """Exact equality of step results (NaN equal to NaN), recursively."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return isinstance(b, (list, tuple)) and len(a) == len(b) and all(map(_same, a, b))
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.shape != b.shape or a.dtype != b.dtype:
            return False
        return bool(np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b)


def _finite(obs: Any, what: str) -> None:
    if not np.all(np.isfinite(np.asarray(obs, dtype=np.float64))):
        raise Wrong(f"non-finite observation after {what}: {obs}")


def _step_pair(a: Any, b: Any, action: Any, k: int, label: str) -> None:
    for i in range(k):
        ra, rb = a.step(action), b.step(action)
        if not _same(list(ra), list(rb)):
            raise Wrong(f"{label}: step {i} differs from the twin's: {ra[0]} vs {rb[0]}")
        _finite(ra[0], label)


def twin_check(a: Any, b: Any, action: Any) -> None:
    """``a`` (which refused something) and ``b`` must step, reset and step identically."""
    ca, cb = getattr(a, "unwrapped", a).config, getattr(b, "unwrapped", b).config
    if ca != cb:
        raise Wrong(f"make-time config changed: {ca} vs {cb}")
    _step_pair(a, b, action, 4, "after the refused input")
    ra, rb = a.reset(), b.reset()
    if not _same(list(ra), list(rb)):
        raise Wrong(f"the next unseeded reset differs from the twin's: {ra[0]} vs {rb[0]}")
    _step_pair(a, b, action, 4, "after the next reset")


def _action0(vector: bool) -> Any:
    return np.full((N, 1), 0.3, dtype=np.float32) if vector else np.array([0.3], np.float32)


def probe_reset(
    vector: bool,
    make_kw: dict[str, Any],
    seed: Any = None,
    options: Any = None,
    *,
    first: bool = False,
) -> Callable[[], None]:
    """A failed reset must leave the env as its twin; an accepted one must run finite."""
    maker = make_vector if vector else make_single

    def run() -> None:
        a, b = maker(**make_kw), maker(**make_kw)
        act = _action0(vector)
        if not first:
            for e in (a, b):
                e.reset(seed=7)
            _step_pair(a, b, act, 3, "before")
        try:
            obs, _ = a.reset(seed=seed, options=options)
        except Exception:
            if first:  # never reset: the twin check starts with a seeded reset of both
                for e in (a, b):
                    e.reset(seed=7)
            twin_check(a, b, act)
            raise
        _finite(obs, "reset")
        for _ in range(3):
            res = a.step(act)
            _finite(res[0], "a step after the reset")
            if not vector and (res[2] or res[3]):
                break

    return run


def probe_action(vector: bool, action: Any, same_as: Any = None) -> Callable[[], None]:
    """A refused action leaves the env as its twin; an accepted one acts like ``same_as``."""
    maker = make_vector if vector else make_single

    def run() -> None:
        a, b = maker(), maker()
        for e in (a, b):
            e.reset(seed=3)
        try:
            ra = a.step(action)
        except Exception:
            twin_check(a, b, _action0(vector))
            raise
        if same_as is not None:
            rb = b.step(same_as)
            if not _same(list(ra[:4]), list(rb[:4])):
                raise Wrong(
                    f"acts unlike {same_as!r}: obs {ra[0]} vs {rb[0]}, reward {ra[1]} vs {rb[1]}"
                )
        _finite(ra[0], "the step")

    return run


# ------------------------------------------------------------------------------- actions
def _bad_actions(vector: bool) -> list[tuple[str, Any]]:
    common: list[tuple[str, Any]] = [
        ("None", None), ("str '0.5'", "0.5"), ("bytes", b"0.5"), ("True", True),
        ("np.bool_", np.bool_(False)), ("complex 0.5j", 0.5j), ("dict", {"u": 0.5}),
        ("object()", object()), ("nan", NAN), ("inf", math.inf), ("-inf", -math.inf),
        ("empty list", []), ("ragged list", [[0.1], [0.2, 0.3]]),
    ]  # fmt: skip
    if vector:
        return common + [
            ("shape (N,2)", np.zeros((N, 2))), ("shape (1,N)", np.zeros((1, N))),
            ("shape (2N,)", np.zeros(2 * N)), ("shape (N,1,1)", np.zeros((N, 1, 1))),
            ("shape (N-1,1)", np.zeros((N - 1, 1))), ("shape (0,1)", np.zeros((0, 1))),
            ("scalar 0.5", 0.5), ("0-d array", np.array(0.5)), ("bool array", np.ones((N, 1), bool)),
            ("complex array", np.zeros((N, 1), complex)), ("object array of str", np.full((N, 1), "0.5", object)),
            ("str array", np.full((N, 1), "0.1")), ("NaN in one entry", np.array([[0.0], [NAN], [0.0]])),
            ("inf in one entry", np.array([[0.0], [0.0], [math.inf]], np.float32)),
            ("float16 NaN", np.full((N, 1), NAN, np.float16)),
        ]  # fmt: skip
    return common + [
        ("shape (2,)", np.array([0.5, 0.5])), ("shape (2,2)", np.zeros((2, 2))),
        ("shape (0,)", np.zeros(0)), ("bool array", np.array([True])),
        ("complex array", np.array([0.5 + 0j])), ("object array of a bool", np.array([True], dtype=object)),
        ("str array", np.array(["0.5"])), ("float32 NaN", np.array([NAN], np.float32)),
        ("float16 inf", np.array([math.inf], np.float16)), ("list of two", [0.1, 0.2]),
        ("Fraction", Fraction(1, 2)),
    ]  # fmt: skip


def _good_actions(vector: bool) -> list[tuple[str, Any, Any]]:
    """(name, action, the action it must equal)."""
    if vector:
        ref = np.full((N, 1), 0.5)
        one, mone = np.ones((N, 1)), -np.ones((N, 1))
        return [
            ("(N,) shape", np.full(N, 0.5), ref), ("float64", ref, ref),
            ("list of lists", [[0.5]] * N, ref), ("int64 array", np.ones((N, 1), np.int64), one),
            ("float16", np.full((N, 1), 0.5, np.float16), ref),
            ("5.0 clipped", np.full((N, 1), 5.0), one), ("-1e30 clipped", np.full((N, 1), -1e30), mone),
            ("1e308 clipped", np.full((N, 1), 1e308), one), ("uint8 200 clipped", np.full((N, 1), 200, np.uint8), one),
            ("mixed clip", np.array([[2.0], [-3.0], [0.5]]), np.array([[1.0], [-1.0], [0.5]])),
            ("object array (as_real_array's rule)", np.full((N, 1), 0.5, object), ref),
        ]  # fmt: skip
    ref = np.array([0.5], np.float32)
    one, mone = np.array([1.0]), np.array([-1.0])
    return [
        ("np.float32 scalar", np.float32(0.5), ref), ("np.float64 scalar", np.float64(0.5), ref),
        ("np.int64 scalar", np.int64(1), one), ("Python float", 0.5, ref), ("Python int", -1, mone),
        ("list", [0.5], ref), ("tuple", (0.5,), ref), ("0-d array", np.array(0.5), ref),
        ("shape (1,1)", np.array([[0.5]]), ref), ("float16", np.array([0.5], np.float16), ref),
        ("5.0 clipped", 5.0, one), ("-7 clipped", np.array([-7.0]), mone),
        ("1e308 clipped", np.array([1e308]), one), ("float32 max clipped", np.float32(3.4e38), one),
        ("int8 array clipped", np.array([-100], np.int8), mone),
        ("object array (as_real_array's rule)", np.array([0.5], dtype=object), ref),
    ]  # fmt: skip


def action_cases() -> list[Case]:
    out = []
    for vector in (False, True):
        area = "env-vector" if vector else "env-single"
        for name, act in _bad_actions(vector):
            either = name == "Fraction"
            ref = np.array([0.5], np.float32) if either else None
            out.append(
                Case(
                    area,
                    f"action {name}",
                    EITHER if either else REFUSE,
                    ("action",),
                    probe_action(vector, act, ref),
                )
            )
        for name, act, ref in _good_actions(vector):
            out.append(Case(area, f"action {name}", ACCEPT, (), probe_action(vector, act, ref)))
    return out
