"""The suite's shipped references: reproducible by a (reduced) rebuild, and tamper-proof.

The rebuild runs the blind HJB law and a freshly solved oracle (its own empty leg cache)
through the same rollout a scored policy goes through; the blind law's costs must match
the shipped ones to the bit, the oracle's to its solver's tolerance.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from auv_gym.benchmark import load_references, load_suite
from auv_gym.benchmark import suite as suite_mod


@pytest.fixture
def data_copy(suite_data: Path) -> Path:
    """The ``waypoint-v1`` folder of the loaders' copy of the package data (conftest)."""
    return suite_data / suite_mod.SUITE_VERSION


def test_an_edited_reference_cost_is_refused(
    data_copy: Path, edit_json: Callable[..., None]
) -> None:
    path = data_copy / "references" / "strong.json"
    load_references("strong")  # the untouched copy loads

    def lower(c: dict) -> None:  # type: ignore[type-arg]
        name = next(iter(c["oracle"]["mission"]))
        c["oracle"]["mission"][name][0] -= 1e-9

    edit_json(path, lower)
    load_references.cache_clear()
    with pytest.raises(ValueError, match="strong.json: checksum mismatch"):
        load_references("strong")


def test_an_edited_suite_or_a_reference_of_another_suite_is_refused(
    data_copy: Path, edit_json: Callable[..., None]
) -> None:
    def reseed(c: dict) -> None:  # type: ignore[type-arg]
        c["tiers"]["calm"]["legs"][0]["seeds"][0] += 1

    suite_json = data_copy / "suite.json"
    original = suite_json.read_text(encoding="utf-8")
    edit_json(suite_json, reseed)
    with pytest.raises(ValueError, match="suite.json: checksum mismatch"):
        load_suite()
    # a consistently re-hashed suite no longer matches the references built on the old one
    suite_json.write_text(original, encoding="utf-8")
    edit_json(suite_json, reseed, rehash=True)
    load_suite.cache_clear()
    with pytest.raises(ValueError, match="another suite definition"):
        load_references("calm")


def test_a_reduced_rebuild_reproduces_the_shipped_references(tmp_path: Path) -> None:
    from baselines.suite import compare_references, rebuild_references, reduced_suite

    tier = "currents"
    small = reduced_suite(load_suite(), missions=1, legs=1, episodes=2)
    got = rebuild_references(tier, small, oracle_options={"cache_dir": tmp_path})
    assert {t: len(got["oracle"][t]) for t in ("mission", "leg")} == {"mission": 1, "leg": 1}
    assert compare_references(got) == []  # blind bit for bit, oracle to ORACLE_RTOL
    assert any(tmp_path.rglob("*.npz")), "the oracle must have solved its legs afresh"
    # the comparison has power: one ulp off in a blind cost is reported
    name = next(iter(got["blind"]["leg"]))
    got["blind"]["leg"][name][0] = float(np.nextafter(got["blind"]["leg"][name][0], np.inf))
    assert len(compare_references(got)) == 1


def test_the_blind_reference_law_needs_no_numba() -> None:
    code = (
        "import sys\n"
        "from baselines.suite import blind_agent\n"
        "from auv_gym.benchmark import load_suite\n"
        "from auv_gym.benchmark.runs import run_items, track_config, track_items\n"
        "s = load_suite()\n"
        "run_items(blind_agent('noisy'), track_config(s, 'noisy', 'leg'),"
        " track_items(s, 'noisy', 'leg')[:1], 1)\n"
        "bad = [m for m in ('numba', 'torch') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
