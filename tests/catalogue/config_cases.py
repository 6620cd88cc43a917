"""Catalogue, configs: every field of :class:`auv_gym.AUVConfig` and
:class:`auv_gym.hjb.HJBConfig` with out-of-range, non-finite, wrong-type, huge and NumPy
values, and the memory caps. A NumPy scalar must be accepted and stored as a Python
number of the same value."""

from __future__ import annotations

import math
from decimal import Decimal
from typing import Any

import numpy as np

from auv_gym.config import AUVConfig
from auv_gym.hjb import HJBConfig
from catalogue.core import ACCEPT, REFUSE, Case, Wrong

# field: (a valid value, values below / above its range)
AUV_FLOATS: dict[str, tuple[float, list[float]]] = {
    "v": (0.2, [0.0, 1e3 * 1.01]),
    "sigma": (0.1, [-1e-9, 1e308]),
    "epsilon": (0.2, [-0.1, 1e7]),
    "rho_min": (0.2, [0.0, 1e7]),
    "delta": (0.05, [0.0, 1e4]),
    "r_max": (3.0, [0.1, 1e5]),
    "boundary_penalty": (50.0, [-1.0, 1e13]),
    "dt": (0.05, [0.0, 11.0]),
    "current_strength": (0.3, [-0.1, 1e300]),
    "current_length_scale": (0.2, [1e-300, 1e4]),
    "current_grid_spacing": (0.02, [0.0, 1e4]),
    "max_time": (30.0, [0.0, 1e8]),
    "time_per_leg": (30.0, [0.0, 1e7]),
    "random_mission_min_step": (0.2, [-0.1, 2.0]),
    "v_r": (1.5, [0.0, 1e5]),
}
AUV_INTS: dict[str, tuple[int, list[int]]] = {
    "n_substeps": (2, [0, 10_001]),
    "current_grid_size": (64, [6, 8194, 63]),
    "current_bank_size": (4, [0, 4097]),
    "current_bank_seed": (3, [-1, 2**129]),
    "random_mission_waypoints": (3, [1, 10_001]),
    "noise_chunk": (64, [0, 10**6 + 1]),
}
AUV_CHOICES = {
    "current_model": "stream",
    "current_strength_units": "absolute",
    "obs_mode": "extended",
}
HJB_FLOATS: dict[str, tuple[float, list[float]]] = {
    "v": (0.2, [0.0, 2e3]), "sigma": (0.25, [0.0, 1e308]), "epsilon": (0.2, [-1.0, 1e7]),
    "rho_min": (0.2, [0.0, 1e7]), "delta": (0.05, [0.0, 1e4]), "r_max": (3.0, [0.05, 1e5]),
    "boundary_penalty": (50.0, [-1.0, 1e13]), "tol": (1e-8, [0.0, 2.0]),
}  # fmt: skip
HJB_INTS: dict[str, tuple[int, list[int]]] = {
    "n_r": (16, [1, 100_001]), "n_phi": (16, [2, 15, 100_002]), "n_controls": (5, [0, 4, 10_003]),
}  # fmt: skip
SMALL_HJB = {"n_r": 16, "n_phi": 16, "n_controls": 5}


def _build(cls: type, kw: dict[str, Any]) -> Any:
    base = SMALL_HJB if cls is HJBConfig else {}
    return cls(**{**base, **kw})


def _expect_stored(cls: type, name: str, value: Any, want: Any) -> Any:
    def run() -> None:
        cfg = _build(cls, {name: value})
        got = getattr(cfg, name)
        if type(got) is not type(want) or got != want:
            raise Wrong(f"{name}={value!r} stored as {got!r} ({type(got).__name__}); want {want!r}")

    return run


def _refuse(area: str, cls: type, name: str, label: str, value: Any) -> Case:
    return Case(area, f"{name}={label}", REFUSE, (name,), lambda: _build(cls, {name: value}))


def _float_cases(area: str, cls: type, fields: dict[str, tuple[float, list[float]]]) -> list[Case]:
    out = []
    for name, (ok, bad) in fields.items():
        for v in bad:
            out.append(_refuse(area, cls, name, f"{v:g}", v))
        wrong: list[tuple[str, Any]] = [
            ("nan", math.nan), ("inf", math.inf), ("str", str(ok)), ("None", None), ("True", True),
            ("complex", complex(ok, 1)), ("list", [ok]), ("Decimal", Decimal(str(ok))),
        ]  # fmt: skip
        if name == "max_time":
            wrong = [w for w in wrong if w[0] != "None"]
        for label, v in wrong:
            out.append(_refuse(area, cls, name, label, v))
        f32 = np.float32(ok)
        out.append(
            Case(area, f"{name}=np.float32", ACCEPT, (), _expect_stored(cls, name, f32, float(f32)))
        )
        out.append(Case(area, f"{name}=np.float64 0-d array", ACCEPT, (),
                        _expect_stored(cls, name, np.array(ok), float(ok))))  # fmt: skip
    return out


def _int_cases(area: str, cls: type, fields: dict[str, tuple[int, list[int]]]) -> list[Case]:
    out = []
    for name, (ok, bad) in fields.items():
        for v in bad:
            out.append(_refuse(area, cls, name, str(v) if abs(v) < 1e6 else f"{v:.3g}", v))
        wrong: list[tuple[str, Any]] = [
            ("float", ok + 0.5), ("integral float", float(ok)), ("str", str(ok)), ("None", None),
            ("True", True), ("np.float64", np.float64(ok)),
        ]  # fmt: skip
        for label, v in wrong:
            out.append(_refuse(area, cls, name, label, v))
        for label, v in (
            ("np.int64", np.int64(ok)),
            ("np.int32", np.int32(ok)),
            ("np.uint16", np.uint16(ok)),
        ):
            out.append(Case(area, f"{name}={label}", ACCEPT, (), _expect_stored(cls, name, v, ok)))
    return out


def _choice_cases() -> list[Case]:
    out = []
    for name, ok in AUV_CHOICES.items():
        for label, v in (
            ("bogus", "bogus"),
            ("upper case", ok.upper()),
            ("None", None),
            ("int", 1),
            ("bytes", ok.encode()),
        ):
            out.append(_refuse("config-auv", AUVConfig, name, label, v))
        out.append(
            Case(
                "config-auv",
                f"{name}=np.str_",
                ACCEPT,
                (),
                _expect_stored(AUVConfig, name, np.str_(ok), ok),
            )
        )
    return out


def _memory_cases() -> list[Case]:
    mem = [
        ("grid 8192 x bank 16 (8.6 GiB)", AUVConfig, {"current_grid_size": 8192, "current_bank_size": 16}, "current_grid_size"),
        ("grid 8192 x bank 4096 (2 TiB)", AUVConfig, {"current_grid_size": 8192, "current_bank_size": 4096}, "current_bank_size"),
        ("noise_chunk 1e6 x n_substeps 10", AUVConfig, {"noise_chunk": 10**6, "n_substeps": 10}, "noise_chunk"),
        ("HJB chain 100000 x 100000", HJBConfig, {"n_r": 100_000, "n_phi": 100_000, "n_controls": 41}, "n_r"),
        ("HJB chain 10001 controls x 2000 x 2000", HJBConfig, {"n_r": 2000, "n_phi": 2000, "n_controls": 10_001}, "n_controls"),
    ]  # fmt: skip
    out = [
        Case("config-memory", n, REFUSE, (nm,), lambda c=c, kw=kw: c(**kw)) for n, c, kw, nm in mem
    ]
    peak = [  # the bank fits the cap, its sampling peak (bank + 64 bytes per node) does not
        (
            "grid 8192 x bank 7 (3.5 GiB bank, 7.5 GiB peak)",
            {"current_grid_size": 8192, "current_bank_size": 7},
        ),
        (
            "grid 5200 x bank 12 (2.4 GiB bank, 4.03 GiB peak)",
            {"current_grid_size": 5200, "current_bank_size": 12},
        ),
        (
            "grid 7000 x bank 4 (1.5 GiB bank, 4.4 GiB peak)",
            {"current_grid_size": 7000, "current_bank_size": 4},
        ),
    ]
    out += [
        Case("config-memory", n, REFUSE, ("current_grid_size",), lambda kw=kw: AUVConfig(**kw))
        for n, kw in peak
    ]
    out.append(Case("config-memory", "grid 4096 x bank 23 (4.0 GiB peak, within the cap)", ACCEPT, (),
                    lambda: AUVConfig(current_grid_size=4096, current_bank_size=23)))  # fmt: skip
    return out


def _strength_case(model: str, n: int, h: float, ell: float) -> Any:
    """A bank of these settings must be refused naming the length scale, or sample the
    configured RMS speed (Monte Carlo over 64 fields, 5 standard errors)."""

    def run() -> None:
        from auv_gym.currents import CurrentBank, clear_bank_cache

        cfg = AUVConfig(
            current_model=model,  # type: ignore[arg-type]
            current_length_scale=ell,
            current_grid_size=n,
            current_grid_spacing=h,
            current_bank_size=64,
        )
        bank = CurrentBank.from_config(cfg)
        assert bank is not None
        c = bank._data[:, :n, :n].astype(np.complex128)
        per_field = (np.abs(c) ** 2).mean(axis=(1, 2)) / cfg.current_rms_speed**2
        est, se = float(per_field.mean()), float(per_field.std(ddof=1) / 8.0)
        clear_bank_cache()
        if abs(est - 1.0) > 5.0 * se:
            raise Wrong(f"mean square current {est:.3f} +- {se:.3f} x the configured one")

    return run


def _strength_cases() -> list[Case]:
    """Length scales across and beyond what a bank's torus holds (``n h >= 8 l``)."""
    ok = [("gradient", 48, 0.03, 0.18), ("stream", 40, 0.01, 0.05), ("gradient", 96, 0.02, 0.04)]
    bad = [("stream", 48, 0.03, 0.3), ("gradient", 40, 0.05, 0.9), ("stream", 96, 0.02, 0.75)]
    return [
        Case("config-strength", f"{m} {n} x {h}, l={ell}", want, ("current_length_scale",),
             _strength_case(m, n, h, ell))
        for cases, want in ((ok, ACCEPT), (bad, REFUSE))
        for m, n, h, ell in cases
    ]  # fmt: skip


def _misc_cases() -> list[Case]:
    a = AUVConfig()
    out = [
        Case("config-auv", "replace unknown field", REFUSE, ("bogus",), lambda: a.replace(bogus=1)),
        Case("config-auv", "replace dt=-1", REFUSE, ("dt",), lambda: a.replace(dt=-1.0)),
        Case("config-auv", "positional junk", REFUSE, ("v",), lambda: AUVConfig("fast")),  # type: ignore[arg-type]
        Case("config-hjb", "from_dict unknown", REFUSE, ("bogus",), lambda: HJBConfig.from_dict({"bogus": 1})),
        Case("config-hjb", "from_dict not a dict", REFUSE, ("dict", "HJBConfig", "data"), lambda: HJBConfig.from_dict([1, 2])),  # type: ignore[arg-type]
        Case("config-hjb", "from_env_config not an AUVConfig", REFUSE, ("env_config",), lambda: HJBConfig.from_env_config({"v": 1})),  # type: ignore[arg-type]
        Case("config-hjb", "from_env_config bad grid override", REFUSE, ("n_phi",), lambda: HJBConfig.from_env_config(a, n_phi=3)),
        Case("config-hjb", "from_env_config sigma=0 env", REFUSE, ("sigma",), lambda: HJBConfig.from_env_config(AUVConfig(sigma=0.0))),
        Case("config-auv", "min_step >= r_max - delta", REFUSE, ("random_mission_min_step",),
             lambda: AUVConfig(r_max=1.0, random_mission_min_step=0.95)),
    ]  # fmt: skip
    return out


def config_cases() -> list[Case]:
    return [
        *_float_cases("config-auv", AUVConfig, AUV_FLOATS),
        *_int_cases("config-auv", AUVConfig, AUV_INTS),
        *_choice_cases(),
        *_float_cases("config-hjb", HJBConfig, HJB_FLOATS),
        *_int_cases("config-hjb", HJBConfig, HJB_INTS),
        *_memory_cases(),
        *_strength_cases(),
        *_misc_cases(),
    ]
