"""The two tiers' result records (``BenchmarkResult``, ``InformativeResult``) share one
JSON form and one summary-line frame (:class:`auv_gym.benchmark.policies.TierResult`):
pinned here on hand-written values, strings written out in full."""

from __future__ import annotations

import dataclasses
import json
import typing
from typing import Any

from auv_gym.benchmark.informative_scoring import InformativeResult
from auv_gym.benchmark.policies import TierResult
from auv_gym.benchmark.scoring import BenchmarkResult

INF = float("inf")


def _record(cls: Any, **given: Any) -> Any:
    """``cls`` with ``given`` and a neutral value of each other field's type."""
    neutral = {"str": "x", "float": 0.0, "int": 1}
    rest = {f.name: neutral.get(str(f.type), ()) for f in dataclasses.fields(cls)}
    return cls(**{**rest, **given})


def test_the_waypoint_summary_line_and_json_form() -> None:
    r = _record(BenchmarkResult, tier="calm", score=0.51234, ci=(-INF, 1.25), leg_score=-0.5,
                leg_ci=(-0.75, INF), reached_rate=0.9876, cost=12.345,
                floored={"mission": True, "leg": False})  # fmt: skip
    assert r.summary_line() == (
        "calm: score 0.512 [-inf, 1.250], leg -0.500 [-0.750, inf], reached 98.8 %, cost 12.35"
    )
    d = r.to_dict()
    assert list(d) == [f.name for f in dataclasses.fields(BenchmarkResult)]
    assert d["ci"] == [None, 1.25] and d["leg_ci"] == [-0.75, None]
    assert d["floored"] == {"mission": True, "leg": False}
    json.dumps(d, allow_nan=False)


def test_the_informative_summary_line_and_json_form() -> None:
    rows = ({"name": "default", "ci": (INF, 0.5)},)
    r = _record(InformativeResult, tier="informative", score=1.0625, ci=(0.5, INF),
                information=2.71828, fraction_of_bound=0.4321, reached_rate=1.0,
                missions=rows)  # fmt: skip
    assert r.summary_line() == (
        "informative: score 1.062 [0.500, inf], information 2.718 (43.2 % of bound), "
        "reached 100.0 %"
    )
    d = r.to_dict()
    assert list(d) == [f.name for f in dataclasses.fields(InformativeResult)]
    assert d["ci"] == [0.5, None] and d["missions"] == [{"name": "default", "ci": [None, 0.5]}]
    json.dumps(d, allow_nan=False)


def test_evaluate_is_typed_with_the_result_of_each_tier_family() -> None:
    # before: evaluate was annotated -> BenchmarkResult, yet returned an InformativeResult
    # on the informative tiers; the overloads name each family's result, and their literal
    # tier names are exactly those the tier checks accept
    from auv_gym.benchmark import scoring
    from auv_gym.benchmark.informative_suite import INFORMATIVE_TIER_IDS, INFORMATIVE_TIERS
    from auv_gym.benchmark.tiers import TIER_IDS, TIER_LETTERS, TIERS

    hints = [typing.get_type_hints(f) for f in typing.get_overloads(scoring.evaluate)]
    by_return = {h["return"]: h["tier"] for h in hints}
    assert list(by_return) == [InformativeResult, BenchmarkResult, TierResult]
    assert set(typing.get_args(by_return[InformativeResult])) == {
        *INFORMATIVE_TIERS, *INFORMATIVE_TIER_IDS.values()}  # fmt: skip
    assert set(typing.get_args(by_return[BenchmarkResult])) == {
        *TIERS, *TIER_IDS.values(), *TIER_LETTERS.values()}  # fmt: skip
    assert by_return[TierResult] is str
    assert typing.get_type_hints(scoring.evaluate)["return"] is TierResult
    for name in typing.get_args(by_return[InformativeResult]):
        assert scoring.is_informative(name)
    for name in typing.get_args(by_return[BenchmarkResult]):
        assert not scoring.is_informative(name)
