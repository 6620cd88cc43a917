"""Catalogue, library API: the current's strength at long length scales is covered in
:mod:`catalogue.config_cases`; here the planner's land rule, the world-frame HJB arguments
(NumPy scalars, grids too large to build), the one array coercion rule (actions,
missions, agents' observations), pickling, render before reset, waypoint-buffer memory
and the ``AUV_GYM_DEBUG`` switch."""

from __future__ import annotations

import os
import pickle
import tracemalloc
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import auv_gym  # noqa: F401  (registers AUVWaypoint-v0)
from catalogue.core import ACCEPT, REFUSE, Case, Wrong

GP = {"current_model": "gradient", "current_grid_size": 48, "current_bank_size": 2}


# -- planning: allow_land=False ----------------------------------------------------------
def _land_field(rows: slice, cols: slice) -> Any:
    from auv_gym.fields import UncertaintyField

    lon, lat = np.linspace(-2.0, 2.0, 33), np.linspace(-1.0, 3.0, 33)
    land = np.zeros((33, 33), bool)
    land[rows, cols] = True
    return UncertaintyField(lon, lat, np.linspace(0.1, 1.0, 33 * 33).reshape(33, 33), land)


def _plan(method: str, rows: slice, cols: slice, start: Any, end: Any, n: int) -> Any:
    from auv_gym.planning import AnnealingSchedule, plan_waypoints

    def run() -> None:
        field = _land_field(rows, cols)
        m = plan_waypoints(field, start, end, n=n, method=method, allow_land=False, seed=3,
                           restarts=4, chains=2, schedule=AnnealingSchedule.short())  # fmt: skip
        if field.land_at(m.waypoints[1:-1]).any():
            raise Wrong(f"{method} put interior points on land: {m.waypoints.tolist()}")

    return run


def _planning_cases() -> list[Case]:
    out = []
    # a land band y in [0, 2.125] (wider than V_R = 2) across the field between start and end
    band = (slice(8, 26), slice(None))
    for method in ("greedy", "paper", "adaptive", "random"):
        for n in (3, 4):
            out.append(Case("api-plan", f"{method} n={n}: only land reachable", REFUSE,
                            ("land", "admissible"), _plan(method, *band, [0.3, -0.6], [-0.4, 2.7], n)))  # fmt: skip
    # a land block with sea around it: every method must plan off land
    block = (slice(12, 20), slice(12, 20))
    for method in ("greedy", "paper", "random"):
        out.append(Case("api-plan", f"{method}: sea around a land block", ACCEPT, (),
                        _plan(method, *block, [-1.5, 0.0], [1.5, 2.0], 5)))  # fmt: skip
    return out


# -- world-frame HJB arguments ------------------------------------------------------------
def _resolution(kw: dict[str, Any], want: tuple[Any, ...] | None = None) -> Callable[[], None]:
    def run() -> None:
        from auv_gym.hjb import HJBConfig
        from catalogue.internals import check_resolution

        got = check_resolution(HJBConfig(n_r=20, n_phi=16), **kw)
        if want is not None and (got != want or {type(v) for v in got} - {int, float, type(None)}):
            raise Wrong(f"check_resolution gave {got!r}, not {want!r}")

    return run


def _huge_grid(h: float) -> Callable[[], None]:
    def run() -> None:
        from auv_gym.hjb import HJBConfig
        from catalogue.internals import leg_grid

        tracemalloc.start()
        try:
            leg_grid(HJBConfig(n_r=20, n_phi=16), [0.2, -0.3], [1.1, 0.4], None, 0.6, h, 32)
        finally:
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            if peak > 2**20:
                raise Wrong(f"leg_grid allocated {peak / 2**20:.0f} MiB before refusing")

    return run


def _scalar_solve() -> None:
    from auv_gym.hjb import HJBConfig, solve_leg

    cfg = HJBConfig(n_r=20, n_phi=16)
    kw: dict[str, Any] = {"margin": 0.35, "handover": 0.1, "coarse_to_fine": False}
    a = solve_leg(cfg, [0.0, 0.1], [0.4, -0.1], h=np.float16(0.0625), n_theta=np.uint8(12),
                  tol=np.float64(2e-4), **kw)  # fmt: skip
    b = solve_leg(cfg, [0.0, 0.1], [0.4, -0.1], h=0.0625, n_theta=12, tol=2e-4, **kw)
    if not np.array_equal(a.value, b.value):
        raise Wrong("a solve with NumPy scalars differs from one with Python numbers")


def _hjb_cases() -> list[Case]:
    f32 = float(np.float32(0.03))
    good = [
        ("h np.float32(0.03), n_theta np.int32(10)", {"margin": 0.5, "h": np.float32(0.03), "n_theta": np.int32(10)}, (0.5, f32, 10, None)),
        ("margin np.float16(0.5), n_theta np.uint64(24)", {"margin": np.float16(0.5), "h": 0.02, "n_theta": np.uint64(24)}, (0.5, 0.02, 24, None)),
        ("handover np.float64(0.25), 0-d array h", {"margin": 0.6, "h": np.array(0.04), "n_theta": 8, "handover": np.float64(0.25)}, (0.6, 0.04, 8, 0.25)),
    ]  # fmt: skip
    bad = [
        ("n_theta np.float64(16.0)", {"margin": 0.5, "h": 0.05, "n_theta": np.float64(16.0)}, "n_theta"),
        ("n_theta np.int16(9)", {"margin": 0.5, "h": 0.05, "n_theta": np.int16(9)}, "n_theta"),
        ("h np.bool_(True)", {"margin": 0.5, "h": np.bool_(True), "n_theta": 16}, "h"),
        ("h np.float32(0.2) > delta", {"margin": 0.5, "h": np.float32(0.2), "n_theta": 16}, "h"),
        ("handover np.complex128", {"margin": 0.5, "h": 0.05, "n_theta": 16, "handover": np.complex128(0.2)}, "handover"),
        ("margin np.str_", {"margin": np.str_("0.5"), "h": 0.05, "n_theta": 16}, "margin"),
    ]  # fmt: skip
    out = [Case("api-hjb", n, ACCEPT, (), _resolution(kw, w)) for n, kw, w in good]
    out += [Case("api-hjb", n, REFUSE, (nm,), _resolution(kw)) for n, kw, nm in bad]
    out += [Case("api-hjb", f"leg_grid h={h:g}", REFUSE, ("nodes",), _huge_grid(h))
            for h in (3e-8, 7e-11, 2e-200)]  # fmt: skip
    out.append(
        Case("api-hjb", "solve_leg with np.float16 h, np.uint8 n_theta", ACCEPT, (), _scalar_solve)
    )
    return out


def _vector_env(n: int, **kw: Any) -> Any:
    """The native vector env, as ``gym.make_vec`` gives it."""
    return gym.make_vec("AUVWaypoint-v0", num_envs=n, vectorization_mode="vector_entry_point", **kw)


# -- the one array coercion rule ----------------------------------------------------------
def _step_like_float64(vector: bool, action: Any, want: Any) -> Callable[[], None]:
    """The action must be refused, or step exactly like its float64 value."""

    def run() -> None:
        make = (lambda: _vector_env(3)) if vector else (lambda: gym.make("AUVWaypoint-v0").unwrapped)  # fmt: skip
        a, b = make(), make()
        a.reset(seed=2)
        b.reset(seed=2)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            got = a.step(action)[0]
        if want is not None and not np.array_equal(got, b.step(want)[0]):
            raise Wrong("the action stepped unlike its float64 value")

    return run


def _predict(agent_kind: str, obs: Any, want: Any) -> Callable[[], None]:
    def run() -> None:
        from auv_gym.hjb import HJBConfig, HJBSolution
        from baselines import HeadingLawAgent
        from catalogue.internals import HJBAgent

        if agent_kind == "hjb":
            cfg = HJBConfig(n_r=10, n_phi=8)
            phi = np.linspace(-np.pi, np.pi, 8, endpoint=False)
            table = np.tile(np.sin(phi), (11, 1))
            agent: Any = HJBAgent(HJBSolution.from_tables(cfg, np.zeros_like(table), table))
        else:
            agent = HeadingLawAgent(k=np.float32(2.5))
        got = agent.predict(obs)[0]
        if want is not None and not np.array_equal(got, agent.predict(want)[0]):
            raise Wrong("the observation gave another action than its float64 value")

    return run


def _coercion_cases() -> list[Case]:
    out = []
    actions = [
        ("object array of np.float32", np.array([np.float32(-0.35)], dtype=object), [-0.35]),
        ("longdouble 0.45", np.array([0.45], dtype=np.longdouble), [0.45]),
        ("uint8 array", np.array([1], dtype=np.uint8), [1.0]),
        ("object array of np.int64", np.array([np.int64(-1)], dtype=object), [-1.0]),
        ("bytearray", bytearray(b"\x00"), None), ("memoryview", memoryview(b"\x01"), None),
        ("object array of a np.bool_", np.array([np.bool_(False)], dtype=object), None),
        ("object array of a str", np.array(["0.1"], dtype=object), None),
        ("object array of a list", np.array([None], dtype=object), None),
        ("longdouble 1e3000", np.array([np.longdouble("1e3000")]), None),
        ("longdouble -1e-4000 (underflow to -0)", np.array([np.longdouble("-1e-4000")]), [-0.0]),
    ]  # fmt: skip
    for vector in (False, True):
        area = "api-vector-action" if vector else "api-single-action"
        for name, a, want in actions:
            if vector and isinstance(a, np.ndarray):
                a, want = (
                    np.repeat(a[None, :], 3, axis=0),
                    None if want is None else np.full((3, 1), want[0]),
                )
            elif not vector and want is not None:
                want = np.array(want)
            expect = ACCEPT if want is not None else REFUSE
            out.append(Case(area, name, expect, ("action",), _step_like_float64(vector, a, want)))
    observations = [
        ("str array", np.array(["1.0", "0.2"]), None), ("bool array", np.array([True, False]), None),
        ("complex", np.array([1.0, 0.2j]), None), ("bytearray", bytearray(b"\x01\x02"), None),
        ("object with None", np.array([1.0, None], dtype=object), None),
        ("object of floats", np.array([1.2, -0.4], dtype=object), np.array([1.2, -0.4])),
        ("longdouble batch", np.array([[1.2, -0.4], [0.5, 2.0]], dtype=np.longdouble), np.array([[1.2, -0.4], [0.5, 2.0]])),
        ("list of np.float16", [np.float16(1.5), np.float16(0.25)], np.array([1.5, 0.25])),
    ]  # fmt: skip
    for kind in ("hjb", "heading"):
        for name, obs, want in observations:
            expect = ACCEPT if want is not None else REFUSE
            out.append(Case(f"api-agent-{kind}", name, expect, ("observation",), _predict(kind, obs, want)))  # fmt: skip
    return out


# -- pickling, render, buffers, debug ------------------------------------------------------
def _pickled_steps(kw: dict[str, Any]) -> Callable[[], None]:
    def run() -> None:
        env = gym.make("AUVWaypoint-v0", **kw)
        env.reset(seed=8)
        copy = pickle.loads(pickle.dumps(env))
        for k in range(25):
            a = np.array([np.sin(k)], np.float32)
            ra, rb = env.step(a), copy.step(a)
            if not (np.array_equal(ra[0], rb[0]) and ra[1:4] == rb[1:4]):
                raise Wrong(f"the unpickled env stepped differently at step {k}")
            if ra[2] or ra[3]:
                env.reset(seed=k)
                copy.reset(seed=k)

    return run


def _cloned_steps(env_id: str, clone: str, kw: dict[str, Any]) -> Callable[[], None]:
    def run() -> None:
        import copy as copying

        env = gym.make(env_id, **kw)
        env.reset(seed=4)
        twin = pickle.loads(pickle.dumps(env)) if clone == "pickle" else copying.deepcopy(env)
        for k in range(20):
            a = np.full(env.action_space.shape, np.cos(k), env.action_space.dtype)
            ra, rb = env.step(a), twin.step(a)
            oa, ob = (ra[0], rb[0]) if isinstance(ra[0], dict) else ({"o": ra[0]}, {"o": rb[0]})
            if not (all(np.array_equal(oa[n], ob[n]) for n in oa) and ra[1:4] == rb[1:4]):
                raise Wrong(f"the {clone}d {env_id} stepped differently at step {k}")
            if ra[2] or ra[3]:
                break

    return run


def _render_before_reset(mode: str) -> None:
    gym.make("AUVWaypoint-v0", render_mode=mode, **GP).unwrapped.render()


def _wide_missions() -> None:
    env = _vector_env(2048, noise_chunk=2)
    env.reset(seed=0, options={"mission": [[0.0005 * k, 0.0] for k in range(70_000)]})


def _debug(value: str) -> Callable[[], None]:
    def run() -> None:
        from baselines.cli import main

        old = os.environ.get("AUV_GYM_DEBUG")
        os.environ["AUV_GYM_DEBUG"] = value
        try:
            main(
                [
                    "evaluate",
                    "--missions-dir",
                    str(Path("/nonexistent") / "m"),
                    "--out",
                    "/nonexistent/o",
                ]
            )
        except SystemExit as exc:
            if exc.code != 2:
                raise Wrong(f"exit {exc.code}") from None
        else:
            raise Wrong("no error at all")
        finally:
            if old is None:
                os.environ.pop("AUV_GYM_DEBUG", None)
            else:
                os.environ["AUV_GYM_DEBUG"] = old

    return run


def _misc_cases() -> list[Case]:
    out = [
        Case("api-env", "pickle gym.make GP stream, extended obs", ACCEPT, (),
             _pickled_steps({**GP, "current_model": "stream", "obs_mode": "extended"})),
        Case("api-env", "pickle gym.make GP gradient, patch obs, 2 substeps", ACCEPT, (),
             _pickled_steps({**GP, "obs_mode": "patch", "n_substeps": 2})),
        Case("api-env", "missions 70000 points x 2048 envs (2.1 GiB buffer)", REFUSE, ("num_envs, mission",), _wide_missions),
    ]  # fmt: skip
    clones = [
        ("AUVInformative-v0", "pickle", {}),
        ("AUVInformative-Short-v0", "deepcopy", {}),
        ("AUVInformative-Long-v0", "pickle", {}),
        ("AUVInformative-v0", "pickle", {"field": "random"}),
        ("AUVWaypoint-Noisy-v0", "deepcopy", {}),
        ("AUVWaypoint-Strong-v0", "pickle", {}),
    ]
    out += [
        Case("api-env", f"{c} {i} {kw or ''}", ACCEPT, (), _cloned_steps(i, c, kw))
        for i, c, kw in clones
    ]
    out.append(
        Case(
            "api-env",
            "AUVInformative-v0 unwrapped render before reset",
            ACCEPT,
            (),
            lambda: gym.make("AUVInformative-v0").unwrapped.render(),
        )
    )
    out += [Case("api-env", f"render {m} before reset", REFUSE, ("reset",), lambda m=m: _render_before_reset(m),
                 errors=(RuntimeError,)) for m in ("rgb_array", "human")]  # fmt: skip
    out += [Case("api-debug", f"AUV_GYM_DEBUG={v!r}: one line, exit 2", ACCEPT, (), _debug(v))
            for v in ("0", "False", " off ", "NO", "00", "debug")]  # fmt: skip
    return out


def _simulate(**kw: Any) -> Callable[[], None]:
    def run() -> None:
        from auv_gym.hjb import HJBConfig, solve_hjb
        from catalogue.internals import simulate_feedback

        args: dict[str, Any] = {"r0": 1.0, "phi0": 0.0, "n_episodes": 2, "dt": 0.1,
                                "rng": np.random.default_rng(0), **kw}  # fmt: skip
        sol = solve_hjb(HJBConfig(n_r=10, n_phi=8))
        simulate_feedback(sol, args.pop("r0"), args.pop("phi0"), **args)

    return run


def _peaks(**kw: Any) -> Callable[[], None]:
    def run() -> None:
        from auv_gym.fields import random_peaks_field

        random_peaks_field(np.random.default_rng(0), **kw)

    return run


def _np_plan(method: str) -> Callable[[], None]:
    def run() -> None:
        import json
        import tempfile

        from auv_gym.fields import UncertaintyField
        from auv_gym.planning import AnnealingSchedule, plan_waypoints

        sched = AnnealingSchedule(t0=np.float64(10.0), cooling=np.float32(0.8),
                                  max_attempts=np.int16(40))  # fmt: skip
        m = plan_waypoints(UncertaintyField.default(), n=np.uint8(4), d_r=np.float64(0.2),
                           v_r=np.float32(1.5), seed=np.uint16(2), schedule=sched, method=method,
                           chains=np.int8(2), restarts=np.int64(2), within_bounds=np.bool_(True))  # fmt: skip
        with tempfile.TemporaryDirectory() as d:
            m.to_json(Path(d) / "m.json")
            json.loads((Path(d) / "m.json").read_text())

    return run


def _caps_cases() -> list[Case]:
    sims = [
        ("r0", -0.5),
        ("sigma", -0.1),
        ("max_time", 0.0),
        ("phi0", "1"),
        ("rng", 3),
        ("n_episodes", 10**11),
        ("max_time", 1e12),
    ]
    peaks = [
        ("resolution", 1e-7),
        ("resolution", 0.0),
        ("n_peaks", 10**10),
        ("margin", 4.5),
        ("heights", (2.0, 1.0)),
        ("box", (0.0, 8.0, 8.0, 0.0)),
    ]
    out = [
        Case(
            "api-simulate",
            f"simulate_feedback {k}={v!r}",
            REFUSE,
            (k.split("_")[0],),
            _simulate(**{k: v}),
        )
        for k, v in sims
    ]
    out += [
        Case("api-fields", f"random_peaks_field {k}={v!r}", REFUSE, (k,), _peaks(**{k: v}))
        for k, v in peaks
    ]
    out.append(
        Case(
            "api-simulate",
            "simulate_feedback NumPy scalars",
            ACCEPT,
            (),
            _simulate(r0=np.float32(1.0), dt=np.float16(0.1), n_episodes=np.uint8(2)),
        )
    )
    for m in ("adaptive", "random"):
        out.append(Case("api-plan", f"{m}: NumPy-scalar arguments, saved as JSON", ACCEPT, (),
                        _np_plan(m)))  # fmt: skip
    return out  # fmt: skip


def _benchmark_cases() -> list[Case]:
    def ci(x: Any, c: float) -> Callable[[], Any]:
        from catalogue.internals import mean_halfwidth

        return lambda: mean_halfwidth(x, c)

    def score(tier: str, cost: float) -> Callable[[], Any]:
        from auv_gym.benchmark import get_normalized_score

        def run() -> None:
            if not np.isfinite(get_normalized_score(tier, cost)):
                raise Wrong(f"get_normalized_score({tier!r}, {cost!r}) is not finite")

        return run

    return [
        Case("api-stats", "mean_halfwidth confidence=1.5", REFUSE, ("confidence",), ci([1.0, 2.0], 1.5)),
        Case("api-stats", "mean_halfwidth confidence=2.0", REFUSE, ("confidence",), ci(np.zeros(3), 2.0)),
        Case("api-score", "get_normalized_score cost=-5.0", REFUSE, ("cost",), score("calm", -5.0)),
        Case("api-score", "get_normalized_score cost=1e308", REFUSE, ("cost",), score("calm", 1e308)),
        Case("api-score", "get_normalized_score tier letter 'a'", ACCEPT, (), score("a", 3.0)),
    ]  # fmt: skip


def api_cases() -> list[Case]:
    return [*_planning_cases(), *_hjb_cases(), *_coercion_cases(), *_misc_cases(), *_caps_cases(),
            *_benchmark_cases()]  # fmt: skip
