"""Catalogue, environments: seeds, reset options and make-time arguments (single and
vector). Each refused reset is checked against a twin (see :mod:`catalogue.env_cases`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from catalogue.core import ACCEPT, EITHER, REFUSE, Case, Wrong
from catalogue.env_cases import CURRENTS, MISSION, NAN, N, make_single, make_vector, probe_reset

BIG = 1e15


def _bad_missions() -> list[tuple[str, Any]]:
    return [
        ("one point", [[0.0, 0.0]]), ("three columns", [[0, 0, 0], [1, 1, 1]]),
        ("NaN coordinate", [[0.0, 0.0], [NAN, 1.0]]), ("inf coordinate", [[0.0, 0.0], [math.inf, 0.0]]),
        ("coordinate 1e15", [[BIG, BIG], [BIG + 1.0, BIG]]), ("coordinate 1e4+1", [[1e4 + 1, 0.0], [1e4, 0.0]]),
        ("strings", [["a", "b"], ["c", "d"]]), ("a string", "[[0,0],[1,1]]"), ("5", 5),
        ("ragged", [[0.0, 0.0], [1.0]]), ("complex", np.array([[0, 0], [1j, 1]])),
        ("bool array", np.ones((2, 2), bool)), ("leg longer than r_max - delta", [[0, 0], [3.5, 0]]),
        ("empty", []), ("3-D array", np.zeros((2, 2, 2))),
    ]  # fmt: skip


def _bad_headings() -> list[tuple[str, Any]]:
    return [
        ("NaN", NAN), ("inf", math.inf), ("str '1'", "1"), ("True", True), ("complex", 1j),
        ("dict", {"h": 1}), ("np.bool_", np.bool_(True)), ("1e400 overflow", float("1e400")),
    ]  # fmt: skip


def _bad_seeds() -> list[tuple[str, Any]]:
    return [
        ("-1", -1), ("1.5", 1.5), ("2.0 float", 2.0), ("str '3'", "3"), ("True", True),
        ("np.float64", np.float64(3)), ("complex", 3j), ("nan", NAN), ("np.int64(-2)", np.int64(-2)),
    ]  # fmt: skip


def _bad_configs() -> list[tuple[str, Any, tuple[str, ...]]]:
    return [
        ("dt=0", {"dt": 0}, ("dt",)), ("dt=nan", {"dt": NAN}, ("dt",)),
        ("sigma=1e308", {"sigma": 1e308}, ("sigma",)), ("unknown field", {"bogus": 1}, ("bogus",)),
        ("obs_mode (make-only)", {"obs_mode": "extended"}, ("obs_mode",)),
        ("not a dict (list)", [("dt", 0.05)], ("config",)), ("not a dict (str)", "dt=0.05", ("config",)),
        ("n_substeps=1.5", {"n_substeps": 1.5}, ("n_substeps",)),
        ("current_model bogus", {"current_model": "bogus"}, ("current_model",)),
        ("bank over 4 GiB", {"current_grid_size": 8192, "current_bank_size": 64}, ("current_grid_size",)),
        ("kernel not resolved", {"current_model": "gradient", "current_length_scale": 1e-6}, ("current_length_scale", "grid")),
        ("torus narrower than l", {"current_model": "gradient", "current_length_scale": 100.0}, ("current_length_scale", "grid")),
        ("r_max below delta", {"r_max": 0.05}, ("r_max",)),
        ("torus under 8 l (l=2.2, default grid)", {"current_model": "gradient", "current_length_scale": 2.2}, ("current_length_scale",)),
        ("torus under 8 l (stream, 128 x 0.1, l=1.7)", {"current_model": "stream", "current_grid_size": 128, "current_grid_spacing": 0.1, "current_length_scale": 1.7}, ("current_length_scale",)),
        ("torus under 8 l (grid 16, l=0.06)", {"current_model": "gradient", "current_grid_size": 16, "current_length_scale": 0.06}, ("current_length_scale",)),
        ("bank peak over 4 GiB (5200 x 12)", {"current_grid_size": 5200, "current_bank_size": 12}, ("current_grid_size",)),
    ]  # fmt: skip


#: A valid config change (or none) with a bad option next to it: nothing may be committed.
HALF: list[tuple[str, Any, Any, tuple[str, ...]]] = [
    ("config ok + bad mission", 0, {"config": {"dt": 0.05}, "mission": [[0, 0], [NAN, 0]]}, ("mission",)),
    ("config ok + bad heading", 0, {"config": {"dt": 0.05}, "heading": NAN}, ("heading",)),
    ("config ok + bad seed", -1, {"config": {"dt": 0.05}}, ("seed",)),
    ("currents on + bad mission", 0, {"config": CURRENTS, "mission": [[0, 0]]}, ("mission",)),
    ("config shrinks r_max under the make mission", 0, {"config": {"r_max": 0.8}}, ("mission", "r_max")),
    ("unknown key", 0, {"bogus": 1}, ("bogus",)), ("options a list", 0, [("heading", 0.0)], ("options",)),
    ("options a str", 0, "heading=0", ("options",)), ("options 5", 0, 5, ("options",)),
]  # fmt: skip
#: Valid resets (seed, options): they must run with finite observations.
GOOD: list[tuple[str, Any, Any]] = [
    ("seed np.int64", np.int64(5), None), ("seed 2**100", 2**100, None),
    ("heading np.float32", 0, {"heading": np.float32(1.0)}), ("heading 1e6 rad", 0, {"heading": 1e6}),
    ("mission at 1e4 corner", 0, {"mission": [[9999.0, 9999.0], [9998.0, 9999.0]]}),
    ("mission int array", 0, {"mission": np.array([[0, 0], [1, 1]])}),
    ("config np.float32 dt", 0, {"config": {"dt": np.float32(0.05)}}),
    ("config np.int64 n_substeps", 0, {"config": {"n_substeps": np.int64(2)}}),
    ("config extremes sigma=1e3 dt=10", 0, {"config": {"sigma": 1e3, "dt": 10.0}}),
    ("config extremes v=1e3 r_max=1e4", 0, {"config": {"v": 1e3, "r_max": 1e4, "dt": 10.0}}),
    ("config strong current 1e3 absolute", 0, {"config": {**CURRENTS, "current_strength": 1e3, "current_strength_units": "absolute"}}),
    ("config epsilon=1e6 penalty=1e12", 0, {"config": {"epsilon": 1e6, "boundary_penalty": 1e12}}),
    ("config l = torus / 8 (64 x 0.025, l=0.2)", 0, {"config": {**CURRENTS, "current_length_scale": 0.2}}),
    ("config {} restores", 0, {"config": {}}), ("options None", 0, None),
]  # fmt: skip


def _refusals() -> list[tuple[str, Any, Any, tuple[str, ...]]]:
    """(name, seed, options, names) of the resets both envs must refuse."""
    out = [(f"mission {n}", 0, {"mission": m}, ("mission",)) for n, m in _bad_missions()]
    out += [(f"heading {n}", 0, {"heading": h}, ("heading",)) for n, h in _bad_headings()]
    out += [(f"seed {n}", s, None, ("seed",)) for n, s in _bad_seeds()]
    out += [(f"config {n}", 0, {"config": c}, names) for n, c, names in _bad_configs()]
    return out + HALF


def _shared_cases(vector: bool) -> list[Case]:
    area = "env-vector" if vector else "env-single"
    out = []
    for name, seed, opts, names in _refusals():
        kw = {"mission": MISSION} if "make mission" in name else {}
        out.append(Case(area, f"reset {name}", REFUSE, names, probe_reset(vector, kw, seed, opts)))
    for name, seed, opts in GOOD:
        out.append(Case(area, f"reset {name}", ACCEPT, (), probe_reset(vector, {}, seed, opts)))
    moves = _moves_far_out(vector)
    out.append(Case(area, "reset mission at 1e4: the vehicle moves", ACCEPT, (), moves))
    return out


def _moves_far_out(vector: bool) -> Any:
    """At |x| = 1e4 (the documented bound) a step must still move the vehicle by ~v dt."""

    def run() -> None:
        env = (make_vector if vector else make_single)(sigma=0.0)
        mission = [[-9999.5, 9999.5], [-9998.5, 9999.5]]
        env.reset(seed=0, options={"mission": mission, "heading": 0.0})
        act = np.zeros((N, 1)) if vector else np.zeros(1)
        info: dict[str, Any] = {}
        for _ in range(10):
            info = env.step(act)[-1]
        x = np.asarray(info["x"] if vector else info["position"][0], dtype=np.float64).ravel()[0]
        moved = x - mission[0][0]
        if not 0.9 * 10 * 0.15 * 0.02 < moved < 1.1 * 10 * 0.15 * 0.02:
            raise Wrong(f"10 steps of v dt = 3e-3 moved x by {moved!r}")

    return run


def _vector_cases() -> list[Case]:
    area = "env-vector"
    bad = [
        ("missions=5", {"missions": 5}, ("missions",)), ("missions wrong length", {"missions": [MISSION] * 2}, ("missions",)),
        ("missions one bad", {"missions": [MISSION, [[0, 0]], MISSION]}, ("missions",)),
        ("missions a str", {"missions": "abc"}, ("missions",)),
        ("mission and missions", {"mission": MISSION, "missions": [MISSION] * N}, ("mission",)),
        ("heading wrong length", {"heading": [0.0, 1.0]}, ("heading",)),
        ("heading NaN in list", {"heading": [0.0, NAN, 1.0]}, ("heading",)),
        ("heading 2-D", {"heading": np.zeros((N, 1))}, ("heading",)),
        ("reset_mask ints", {"reset_mask": [0, 1, 2, 3]}, ("reset_mask",)),
        ("reset_mask 0/1 ints", {"reset_mask": [1, 0, 1]}, ("reset_mask",)),
        ("reset_mask wrong length", {"reset_mask": np.ones(N + 1, bool)}, ("reset_mask",)),
        ("reset_mask str", {"reset_mask": "all"}, ("reset_mask",)), ("reset_mask True", {"reset_mask": True}, ("reset_mask",)),
        ("reset_mask + config", {"reset_mask": np.ones(N, bool), "config": {"dt": 0.05}}, ("reset_mask", "config")),
        ("current_placements without currents", {"current_placements": [(0, 0.0, 0.0, 0)] * N}, ("current_placements",)),
        ("mask ok + bad missions", {"reset_mask": np.array([True, False, True]), "missions": [MISSION] * 2}, ("missions",)),
    ]  # fmt: skip
    out = [
        Case(area, f"reset {n}", REFUSE, names, probe_reset(True, {}, 0, o)) for n, o, names in bad
    ]
    seeds = [("seed list wrong length", [1, 2]), ("seed list with -1", [1, -1, 2]), ("seed list with 1.5", [1, 1.5, 2]),
             ("seed list with str", [1, "2", 3]), ("seed str list", "123")]  # fmt: skip
    out += [Case(area, f"reset {n}", REFUSE, ("seed",), probe_reset(True, {}, s)) for n, s in seeds]
    out.append(Case(area, "first reset with reset_mask", REFUSE, ("reset_mask", "first"),
                    probe_reset(True, {}, 0, {"reset_mask": np.ones(N, bool)}, first=True)))  # fmt: skip
    place = [
        ("field index = bank size", (2, 0.0, 0.0, 0)), ("field -1", (-1, 0.0, 0.0, 0)), ("shift_x -0.1", (0, -0.1, 0.0, 0)),
        ("shift_y = period", (0, 0.0, 1.6, 0)), ("shift NaN", (0, NAN, 0.0, 0)), ("symmetry 8", (0, 0.0, 0.0, 8)),
        ("symmetry 1.0", (0, 0.0, 0.0, 1.0)), ("three items", (0, 0.0, 0.0)), ("a str", "0000"), ("field True", (True, 0.0, 0.0, 0)),
    ]  # fmt: skip
    for n, p in place:
        opts = {"current_placements": [(0, 0.1, 0.1, 0), p, (1, 0.2, 0.3, 7)]}
        out.append(
            Case(
                area,
                f"reset current_placements {n}",
                REFUSE,
                ("current_placements",),
                probe_reset(True, CURRENTS, 0, opts),
            )
        )
    out.append(Case(area, "reset current_placements not N of them", REFUSE, ("current_placements",),
                    probe_reset(True, CURRENTS, 0, {"current_placements": [(0, 0.1, 0.1, 0)]})))  # fmt: skip
    good = [
        ("seed list with None", [1, None, 2], None), ("heading per env", 0, {"heading": np.array([0.0, 1.0, 2.0])}),
        ("missions one each", 0, {"missions": [MISSION, np.array(MISSION) * 0.5, MISSION]}),
        ("reset_mask partial", 0, {"reset_mask": np.array([True, False, True])}),
        ("reset_mask none", 0, {"reset_mask": np.zeros(N, bool)}),
    ]  # fmt: skip
    out += [Case(area, f"reset {n}", ACCEPT, (), probe_reset(True, {}, s, o)) for n, s, o in good]
    out.append(Case(area, "reset current_placements valid (np ints)", ACCEPT, (), probe_reset(
        True, CURRENTS, 0, {"current_placements": [(np.int64(1), np.float32(0.5), 1.0, np.int8(7))] * N})))  # fmt: skip
    return out


def _single_cases() -> list[Case]:
    area = "env-single"
    out = [Case(area, "reset current_placement with currents", EITHER, ("current_placement",),
                probe_reset(False, CURRENTS, 0, {"current_placement": (0, 0.1, 0.1, 0)}))]  # fmt: skip
    for n, p in [
        ("symmetry 8", (0, 0.0, 0.0, 8)),
        ("shift NaN", (0, NAN, 0.0, 0)),
        ("a str", "0000"),
    ]:
        out.append(Case(area, f"reset current_placement {n}", REFUSE, ("current_placement",),
                        probe_reset(False, CURRENTS, 0, {"current_placement": p})))  # fmt: skip
    out.append(Case(area, "reset missions (vector-only option)", REFUSE, ("missions",),
                    probe_reset(False, {}, 0, {"missions": [MISSION]})))  # fmt: skip
    return out


def _make_cases() -> list[Case]:
    def make(vector: bool, **kw: Any) -> Any:
        return lambda: (make_vector if vector else make_single)(**kw).reset(seed=0)

    out = []
    for vector in (False, True):
        area = "env-vector" if vector else "env-single"
        bad = [
            ("unknown kwarg", {"bogus": 1}, ("bogus",)), ("config not an AUVConfig", {"config": {"dt": 0.1}}, ("config",)),
            ("mission NaN", {"mission": [[0, 0], [NAN, 1]]}, ("mission",)), ("dt str", {"dt": "0.02"}, ("dt",)),
            ("render_mode bogus", {"render_mode": "bogus"}, ("render",)), ("obs_mode bogus", {"obs_mode": "full"}, ("obs_mode",)),
        ]  # fmt: skip
        out += [Case(area, f"make {n}", REFUSE, names, make(vector, **kw)) for n, kw, names in bad]
        out.append(Case(area, "make dt=np.float32", ACCEPT, (), make(vector, dt=np.float32(0.05))))
    for n, k in [
        ("0", 0),
        ("-1", -1),
        ("1.5", 1.5),
        ("'2'", "2"),
        ("True", True),
        ("2**30 (noise memory)", 2**30),
    ]:
        run = lambda k=k: make_vector_n(k)  # noqa: E731
        out.append(Case("env-vector", f"make_vec num_envs={n}", REFUSE, ("num_envs",), run))
    out.append(
        Case(
            "env-vector",
            "make_vec num_envs=np.int64(2)",
            ACCEPT,
            (),
            lambda: make_vector_n(np.int64(2)),
        )
    )
    return out


def make_vector_n(n: Any) -> None:
    import gymnasium as gym

    venv = gym.make_vec("AUVWaypoint-v0", num_envs=n, vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=0)
    if obs.shape != (int(n), 2):
        raise Wrong(f"observation shape {obs.shape}")


def reset_cases() -> list[Case]:
    return [
        *_shared_cases(False),
        *_shared_cases(True),
        *_vector_cases(),
        *_single_cases(),
        *_make_cases(),
    ]
