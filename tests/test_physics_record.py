"""The physics record: the seven fields the env's and the solver's configs share are one
definition with one validation (auv_gym.config.Physics), and the shared JSON keys (the
HJB cache key) are what they were."""

from __future__ import annotations

import dataclasses
import json

import pytest

from auv_gym.config import PHYSICS_FIELDS, AUVConfig, Physics
from auv_gym.envs.informative_config import InformativeConfig
from auv_gym.hjb import HJBConfig

SEVEN = ("v", "sigma", "epsilon", "rho_min", "delta", "r_max", "boundary_penalty")


def test_both_configs_extend_the_one_record_with_its_fields_first() -> None:
    assert PHYSICS_FIELDS == SEVEN
    for cls in (AUVConfig, HJBConfig):
        assert issubclass(cls, Physics)
        names = [f.name for f in dataclasses.fields(cls)]
        assert tuple(names[:7]) == SEVEN and len(set(names)) == len(names)
        # One definition: no subclass redeclares a physics field.
        assert not set(SEVEN) & set(cls.__dict__.get("__annotations__", {}))


@pytest.mark.parametrize(
    ("field", "bad", "message"),
    [
        ("v", 0.0, r"v must be .*\[1e-06, 1000"),
        ("epsilon", -1.0, r"epsilon must be .*\[0"),
        ("rho_min", 2e6, r"rho_min must be .*1000000.0\]"),
        ("r_max", 0.05, r"r_max must be .*\(delta"),
        ("boundary_penalty", float("nan"), "boundary_penalty"),
        ("delta", True, "delta"),
    ],
)
def test_bad_physics_is_refused_alike_by_every_config(
    field: str, bad: object, message: str
) -> None:
    errors = []
    for cls in (Physics, AUVConfig, HJBConfig):
        with pytest.raises(ValueError, match=message) as info:
            cls(**{field: bad})
        errors.append(str(info.value))
    assert errors[0] == errors[1] == errors[2]


def test_sigma_zero_is_a_valid_env_but_not_a_valid_chain() -> None:
    assert AUVConfig(sigma=0.0).sigma == 0.0
    with pytest.raises(ValueError, match=r"sigma must be .*\[1e-06, 1000"):
        HJBConfig(sigma=0.0)


def test_keywords_numpy_scalars_and_the_physics_view() -> None:
    np = pytest.importorskip("numpy")
    env = AUVConfig(v=np.float32(0.2), sigma=0.25, r_max=4.0, dt=0.01)
    assert type(env.v) is float and env.dt == 0.01
    hjb = HJBConfig.from_env_config(env, n_r=40)
    assert (
        hjb.physics() == env.physics() == Physics(v=float(np.float32(0.2)), sigma=0.25, r_max=4.0)
    )
    assert hjb.n_r == 40 and hjb.physics() != HJBConfig().physics()
    with pytest.raises(ValueError, match="unknown AUVConfig field"):
        env.replace(n_r=3)


def test_the_hjb_json_key_is_the_flat_dict_of_its_eleven_fields() -> None:
    """The cache key hashes ``to_json``: it must stay the flat, sorted dict of the fields
    (written out here independently), so existing cache files keep their names."""
    c = HJBConfig(sigma=0.25, n_r=60)
    want = {
        "v": 0.15, "sigma": 0.25, "epsilon": 0.1, "rho_min": 0.15, "delta": 0.1,
        "r_max": 3.5, "boundary_penalty": 100.0, "n_r": 60, "n_phi": 128,
        "n_controls": 41, "tol": 1e-10,
    }  # fmt: skip
    assert c.to_json() == json.dumps(want, sort_keys=True)
    assert HJBConfig.from_dict(want) == c


def test_the_world_leg_refuses_a_relative_solution_of_other_physics() -> None:
    """``solve_leg``'s handover compares the two physics records: a relative solution
    solved for another speed is refused before any sweep, one of the same physics is used."""
    pytest.importorskip("numba")
    from auv_gym.hjb import solve_hjb, solve_leg

    config = HJBConfig(n_r=20, n_phi=16, n_controls=5)
    other = solve_hjb(config.replace(v=0.2), method="policy_iteration")
    with pytest.raises(ValueError, match="blind must be the HJBSolution of the leg's physics"):
        solve_leg(config, (0.0, 0.0), (0.5, 0.0), None, h=0.1, n_theta=8, handover=0.3, blind=other)
    same = solve_hjb(config.replace(tol=1e-6), method="policy_iteration")
    leg = solve_leg(
        config, (0.0, 0.0), (0.5, 0.0), None, h=0.1, n_theta=8, handover=0.3, blind=same
    )
    assert leg.handover == 0.3


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: AUVConfig(patch_size=4), r"patch_size must be an odd integer in \[1, 15\]; got 4"),
        (lambda: HJBConfig(n_controls=40), r"n_controls must be an odd integer in \[1, 10001\]"),
        (
            lambda: InformativeConfig(patch_size=8),
            r"patch_size must be an odd integer in \[1, 31\]",
        ),
    ],
)
def test_the_shared_odd_check_names_the_field_and_range(make, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make()
