"""Config fields: every input is either accepted as documented or refused naming the field.

The expected ranges below are written out from the docstrings of ``AUVConfig`` and
``HJBConfig`` (and their memory caps), independently of the code that enforces them; each
field is varied alone from the defaults, so the cross-field limits the defaults imply are
folded into the ranges (e.g. ``r_max > delta + random_mission_min_step = 0.4``).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auv_gym.config import AUVConfig
from auv_gym.hjb import HJBConfig


@dataclass(frozen=True)
class Spec:
    kind: str  # "real", "int", "even", "odd"
    lo: float
    hi: float
    lo_open: bool = False
    hi_open: bool = False
    none_ok: bool = False
    extra: Callable[[float], bool] | None = None
    """A limit set by another field at its default (the message names both)."""


AUV_SPECS = {
    "v": Spec("real", 1e-6, 1e3),
    "sigma": Spec("real", 0.0, 1e3),
    "epsilon": Spec("real", 0.0, 1e6),
    "rho_min": Spec("real", 1e-6, 1e6),
    # delta < r_max = 3.5 and random_mission_min_step = 0.3 < min(v_r, r_max - delta)
    "delta": Spec("real", 1e-6, 1e3, extra=lambda x: x < 3.5 and 0.3 < min(2.0, 3.5 - x)),
    "r_max": Spec("real", 0.1, 1e4, lo_open=True, extra=lambda x: 0.3 < min(2.0, x - 0.1)),
    "boundary_penalty": Spec("real", 0.0, 1e12),
    "dt": Spec("real", 1e-6, 10.0),
    "n_substeps": Spec("int", 1, 2**20 // 256),  # noise_chunk * n_substeps <= 2^20
    "current_strength": Spec("real", 0.0, 1e3),
    "current_length_scale": Spec("real", 1e-6, 1e3),
    # sampling peak: 16 fields x (n + 1)^2 x 8 bytes + 64 n^2 bytes <= 4 GiB  <=>  n <= 4728
    "current_grid_size": Spec("even", 8, 4728),
    "current_grid_spacing": Spec("real", 1e-6, 1e3),
    "current_bank_size": Spec("int", 1, 2032),  # B x 513^2 x 8 + 64 x 512^2 bytes <= 4 GiB
    "current_bank_seed": Spec("int", 0, 2**128),
    "max_time": Spec("real", 0.0, 1e7, lo_open=True, none_ok=True),
    "time_per_leg": Spec("real", 0.0, 1e6, lo_open=True),
    "random_mission_waypoints": Spec("int", 2, 10_000),
    "v_r": Spec("real", 0.0, 1e4, lo_open=True, extra=lambda x: 0.3 < min(x, 3.5 - 0.1)),
    "random_mission_min_step": Spec("real", 0.0, 2.0, hi_open=True),
    "noise_chunk": Spec("int", 1, 1_000_000),
    "patch_size": Spec("odd", 1, 15),
    "patch_spacing": Spec("real", 1e-6, 1e3),
}

HJB_SPECS = {
    "v": Spec("real", 1e-6, 1e3),
    "sigma": Spec("real", 1e-6, 1e3),
    "epsilon": Spec("real", 0.0, 1e6),
    "rho_min": Spec("real", 1e-6, 1e6),
    "delta": Spec("real", 1e-6, 1e3, extra=lambda x: x < 3.5),
    "r_max": Spec("real", 0.1, 1e4, lo_open=True),
    "boundary_penalty": Spec("real", 0.0, 1e12),
    # 64 bytes x n_controls x (n_r + 1) x n_phi <= 4 GiB at the defaults (41, 120, 128)
    "n_r": Spec("int", 2, 12_786),
    "n_phi": Spec("even", 4, 13_526),
    "n_controls": Spec("odd", 1, 4_331),
    "tol": Spec("real", 0.0, 1.0, lo_open=True),
}


def expected(spec: Spec, value: Any) -> Any:
    """The stored value if the docs say ``value`` is accepted, else ``None``."""
    if value is None:
        return "none" if spec.none_ok else None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        return None
    if spec.kind == "real":
        x: float = float(value)
        if not math.isfinite(x):
            return None
    else:
        if not isinstance(value, numbers.Integral):
            return None
        x = int(value)
        if (spec.kind == "even" and x % 2) or (spec.kind == "odd" and x % 2 == 0):
            return None
    lo_ok = x > spec.lo if spec.lo_open else x >= spec.lo
    hi_ok = x < spec.hi if spec.hi_open else x <= spec.hi
    extra_ok = spec.extra is None or spec.extra(x)
    return x if lo_ok and hi_ok and extra_ok else None


def values_for(spec: Spec) -> st.SearchStrategy[Any]:
    edges = [spec.lo, spec.hi, -spec.hi]
    near = [np.nextafter(e, d) for e in (spec.lo, spec.hi) for d in (-np.inf, np.inf)]
    reals = st.one_of(
        st.floats(allow_nan=True, allow_infinity=True),
        st.floats(min_value=float(spec.lo) - 1, max_value=float(spec.hi) * 2 + 1),
        st.sampled_from(edges + [float(e) for e in near] + [1e308, -1e-300, 1e-300]),
    )
    ints = st.one_of(
        st.integers(min_value=int(spec.lo) - 3, max_value=int(min(spec.hi, 2**70)) + 3),
        st.integers(),
        st.sampled_from([int(spec.lo), int(min(spec.hi, 2**70))]),
    )
    numpy_scalars = st.one_of(
        reals.map(np.float64),
        reals.map(lambda x: np.float32(x) if abs(x) < 3e38 or not math.isfinite(x) else x),
        ints.filter(lambda k: abs(k) < 2**63).map(np.int64),
        ints.filter(lambda k: 0 <= k < 2**32).map(np.uint32),
        ints.filter(lambda k: abs(k) < 2**15).map(np.int16),
    )
    others = st.one_of(
        st.booleans(),
        st.booleans().map(np.bool_),
        st.none(),
        st.text(max_size=4),
        st.sampled_from(["0.5", "1", [1.0], (2,), {"a": 1}, 1 + 0j, np.array([1.0])]),
    )
    return st.one_of(reals, ints, numpy_scalars, others)


def check_field(cls: type, name: str, spec: Spec, value: Any) -> None:
    want = expected(spec, value)
    try:
        config = cls(**{name: value})
    except (ValueError, TypeError) as exc:
        assert want is None, f"{name}={value!r} should be accepted; got {exc}"
        assert name in str(exc), f"the error does not name {name}: {exc}"
        return
    assert want is not None, f"{name}={value!r} was accepted; the docs refuse it"
    stored = getattr(config, name)
    if want == "none":
        assert stored is None
        return
    assert type(stored) is (float if spec.kind == "real" else int)
    assert stored == want
    assert config == cls(**{name: want})  # equal to (and hashes like) the plain-Python one


@pytest.mark.parametrize("name", sorted(AUV_SPECS))
@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_auv_config_field_accepted_or_refused_by_name(name: str, data: st.DataObject) -> None:
    spec = AUV_SPECS[name]
    check_field(AUVConfig, name, spec, data.draw(values_for(spec)))


@pytest.mark.parametrize("name", sorted(HJB_SPECS))
@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_hjb_config_field_accepted_or_refused_by_name(name: str, data: st.DataObject) -> None:
    spec = HJB_SPECS[name]
    check_field(HJBConfig, name, spec, data.draw(values_for(spec)))


def test_every_field_has_a_spec() -> None:
    """A new field must get a documented range (and a line here)."""
    import dataclasses

    auv_fields = {f.name for f in dataclasses.fields(AUVConfig)}
    choice_fields = {"current_model", "current_strength_units", "obs_mode"}
    bool_fields = {"failure_charge"}  # tests/test_env_failure_charge.py
    assert auv_fields - choice_fields - bool_fields == set(AUV_SPECS)
    assert {f.name for f in dataclasses.fields(HJBConfig)} == set(HJB_SPECS)


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"sigma": 1e308, "dt": 10.0}, "sigma"),
        ({"v": 1e300}, "v"),
        ({"current_strength": 1e300, "current_model": "gradient"}, "current_strength"),
        ({"current_length_scale": 1e-300}, "current_length_scale"),
        ({"current_grid_size": 8192, "current_bank_size": 4096}, "current_grid_size"),
        ({"noise_chunk": 1_000_000, "n_substeps": 100}, "noise_chunk"),
        ({"dt": 1e-300}, "dt"),
        ({"current_model": True}, "current_model"),
        ({"obs_mode": ["paper"]}, "obs_mode"),
    ],
)
def test_overflowing_configs_are_refused(changes: dict[str, Any], field: str) -> None:
    with pytest.raises(ValueError, match=field):
        AUVConfig(**changes)


def test_hjb_memory_is_checked_up_front() -> None:
    with pytest.raises(ValueError, match="n_r, n_phi, n_controls"):
        HJBConfig(n_r=100_000, n_phi=100_000)


def test_numpy_scalars_are_stored_as_python_numbers() -> None:
    kw: dict[str, Any] = {
        "dt": np.float32(0.02),
        "n_substeps": np.int64(2),
        "current_bank_size": np.uint8(3),
    }
    c = AUVConfig(**kw)
    assert c.dt == float(np.float32(0.02)) and type(c.dt) is float
    assert c.n_substeps == 2 and type(c.n_substeps) is int
    assert type(c.current_bank_size) is int
    assert AUVConfig(sigma=np.float64(0.05)) == AUVConfig()
    hkw: dict[str, Any] = {"n_r": np.int32(60), "sigma": np.float32(0.25)}
    h = HJBConfig(**hkw)
    assert type(h.n_r) is int and h.to_json() == HJBConfig(n_r=60, sigma=float(h.sigma)).to_json()
