"""The informative suite ``informative-v2`` (issue 19): its random fields are not the
training bank's, its shipped references are tamper-proof and reproducible by a reduced
rebuild, every baseline reaches the end, the certified bound is above every agent on every
mission, and ``evaluate`` scores a plain callable (and ``auv-gym score --tier
informative``) against them."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from auv_gym.benchmark import evaluate, get_normalized_score
from auv_gym.benchmark import informative_suite as isuite
from auv_gym.benchmark.informative_suite import (
    INFORMATIVE_TIERS,
    REFERENCE_AGENTS,
    load_informative_references,
    load_informative_suite,
)


def home(obs: np.ndarray) -> np.ndarray:
    """Heading law straight to the end: ``obs[:, 1]`` is the bearing ``phi`` of the end."""
    return np.clip(3.0 * obs[:, 1], -1.0, 1.0)


@pytest.fixture
def data_copy(suite_data: Path) -> Path:
    """The ``informative-v2`` folder of the loaders' copy of the package data (conftest)."""
    return suite_data / isuite.INFORMATIVE_VERSION


def test_an_edited_reference_or_suite_is_refused(
    data_copy: Path, edit_json: Callable[..., None]
) -> None:
    path = data_copy / "references" / "informative.json"
    load_informative_references("informative")

    def more(c: dict) -> None:  # type: ignore[type-arg]
        c["agents"]["paper"]["delivered"]["default"][0] += 1e-9

    edit_json(path, more)
    load_informative_references.cache_clear()
    with pytest.raises(ValueError, match="informative.json: checksum mismatch"):
        load_informative_references("informative")

    def reseed(c: dict) -> None:  # type: ignore[type-arg]
        c["tiers"]["informative-long"]["seeds"][0] += 100

    edit_json(data_copy / "suite.json", reseed, rehash=True)
    load_informative_suite.cache_clear()
    with pytest.raises(ValueError, match="another tier or suite definition"):
        load_informative_references("informative-long")


def test_a_changed_random_field_is_refused(data_copy: Path, edit_json: Callable[..., None]) -> None:
    def other_field(c: dict) -> None:  # type: ignore[type-arg]
        for m in c["missions"]:
            if m["field"] == "random":
                m["field_index"] += 1

    edit_json(data_copy / "suite.json", other_field, rehash=True)
    with pytest.raises(ValueError, match="field differs from the suite's"):
        load_informative_suite()


def test_no_suite_field_is_a_training_field() -> None:
    """The random missions come from another bank than the training bank (the default
    ``field="random"``): no suite field's SHA-256 is any training field's, and one of them
    has land. Power: the same indices of a bank from the training seed (informative-v1's
    definition) are training fields."""
    from auv_gym.envs.informative_config import InformativeConfig
    from auv_gym.envs.informative_fields import make_bank

    training = {isuite.field_sha256(f) for f in make_bank("random", InformativeConfig()).fields}
    tiers, _ = load_informative_suite()
    fields = {m.name: m.field for t in tiers.values() for m in t.missions}
    random = [f for name, f in fields.items() if name != "default"]
    assert len(random) >= 2
    assert not {isuite.field_sha256(f) for f in random} & training
    assert any(f.land.any() for f in random)
    content = json.loads((isuite.informative_dir() / "suite.json").read_text(encoding="utf-8"))
    assert content["random_field_seed"] != InformativeConfig().random_field_seed
    leak = {**content, "random_field_seed": InformativeConfig().random_field_seed,
            "random_fields": InformativeConfig().random_fields}  # fmt: skip
    for spec in content["missions"]:
        if spec["field"] == "random":
            assert isuite.field_sha256(isuite.mission_field(spec, leak)) in training


def test_an_unknown_suite_version_is_refused_by_name(
    data_copy: Path, edit_json: Callable[..., None]
) -> None:
    def old(c: dict) -> None:  # type: ignore[type-arg]
        c["suite_version"] = "informative-v1"

    edit_json(data_copy / "suite.json", old, rehash=True)
    with pytest.raises(ValueError, match="'informative-v1' is not 'informative-v2'"):
        load_informative_suite()


def test_every_baseline_reaches_the_end_on_the_suite() -> None:
    """Every reference agent reaches the end in all 32 shipped episodes of every mission
    of every tier (the trackers' late-skip guard, the drift clearance and the adaptive
    plan's dock approach, docs/MODEL.md section 6; the reduced rebuild below ties the
    shipped episodes to the code). A reached episode delivers its information (> 0), a
    failed one nothing. Power: the decoupled plans without the guard never arrived at
    T = 40 (0 of 32); the adaptive plan without the dock approach reached 30 of 32 on
    the coastal random-1."""
    tiers, _ = load_informative_suite()
    for tier in INFORMATIVE_TIERS:
        refs = load_informative_references(tier)
        for m in tiers[tier].missions:
            for agent in REFERENCE_AGENTS:
                d, r = refs.delivered[agent][m.name], refs.reached[agent][m.name]
                assert r.all(), (tier, m.name, agent, r.sum())
                assert np.all(d[r] > 0.0) and np.all(d[~r] == 0.0), (tier, m.name, agent)


def test_the_bound_is_above_every_agent_on_every_mission() -> None:
    tiers, _ = load_informative_suite()
    for tier in INFORMATIVE_TIERS:
        refs = load_informative_references(tier)
        for m in tiers[tier].missions:
            bound = refs.bound[m.name]
            assert np.all(np.isfinite(bound)) and np.all(bound > 0)
            for agent in REFERENCE_AGENTS:
                assert np.all(refs.delivered[agent][m.name] <= bound), (tier, m.name, agent)


def test_the_strongest_reference_is_the_best_candidate_and_beats_the_paper() -> None:
    for tier in INFORMATIVE_TIERS:
        refs = load_informative_references(tier)
        means = {a: np.mean([v.mean() for v in refs.delivered[a].values()])
                 for a in REFERENCE_AGENTS}  # fmt: skip
        assert refs.strongest in ("budget_aware", "greedy")
        assert means[refs.strongest] == max(means.values()) > means["paper"]


def test_a_plain_callable_is_scored_against_the_shipped_references() -> None:
    k = 2
    res = evaluate(home, tier="informative-short", episodes=k)
    refs = load_informative_references("informative-short")
    a = np.array([row["information"] for row in res.missions])
    p = np.array([refs.delivered["paper"][r["name"]][:k].mean() for r in res.missions])
    s = np.array([refs.delivered[refs.strongest][r["name"]][:k].mean() for r in res.missions])
    # the score is the paired normalisation, recomputed here from the rows and the refs
    assert res.score == pytest.approx((a.mean() - p.mean()) / (s.mean() - p.mean()), abs=1e-12)
    assert res.ci[0] <= res.score <= res.ci[1]
    assert np.isfinite(res.score) and res.episodes == k
    assert 0.0 <= res.fraction_of_bound <= 1.0 and res.bound > 0
    assert res.to_dict()["tier"] == "informative-short"
    assert res.summary_line().startswith("informative-short: score ")
    # the straight law cannot match the strongest baseline's detours
    assert res.score < 1.0
    assert get_normalized_score("informative-short", res.information) == pytest.approx(
        (res.information - _tier_mean(refs, "paper"))
        / (_tier_mean(refs, refs.strongest) - _tier_mean(refs, "paper"))
    )


def _tier_mean(refs: object, agent: str) -> float:
    return float(np.mean([v.mean() for v in refs.delivered[agent].values()]))  # type: ignore[attr-defined]


def test_informative_inputs_are_checked() -> None:
    with pytest.raises(ValueError, match="obs_mode"):
        evaluate(home, tier="informative", obs_mode="patch", episodes=1)
    with pytest.raises(ValueError, match="obs_config"):
        evaluate(home, tier="informative", episodes=1, obs_config={"sigma": 0.1})
    with pytest.raises(ValueError, match="episodes"):
        evaluate(home, tier="informative", episodes=10_000)
    with pytest.raises(TypeError, match="callable"):
        evaluate(3, tier="informative", episodes=1)
    # before: track was ignored here, so a leg-track normalisation of an information value
    # silently came back as the mission one; the informative tiers have missions only
    with pytest.raises(ValueError, match=r"track must be one of \('mission',\); got 'leg'"):
        get_normalized_score("informative", 0.5, track="leg")
    assert get_normalized_score("informative", 0.5, track="mission") == get_normalized_score(
        "informative", 0.5
    )


def test_a_reduced_rebuild_reproduces_the_shipped_references() -> None:
    from baselines.informative.suite import (
        check_reduced,
        compare_references,
        rebuild_references,
        reduced_tiers,
    )

    tier = "informative-short"
    shipped = load_informative_references(tier).content["plans"]
    got = rebuild_references(
        tier, reduced_tiers(tier, missions=1, episodes=2),
        shipped_budget_plans={m: p["budget_aware"] for m, p in shipped.items()},
    )  # fmt: skip
    assert compare_references(got) == []
    # the comparison has power: one ulp more information in one episode is reported
    d = got["agents"]["greedy"]["delivered"]["default"]
    d[0] = float(np.nextafter(d[0], np.inf))
    assert len(compare_references(got)) == 1
    assert callable(check_reduced)


def test_auv_gym_score_takes_the_informative_tiers(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from baselines.cli import main

    f = tmp_path / "pol.py"
    f.write_text(
        "import numpy as np\n\ndef act(obs):\n    return np.clip(3.0 * obs[:, 1], -1, 1)\n"
    )
    main(["score", f"{f}:act", "--tier", "informative-short", "--episodes", "1"])
    line = capsys.readouterr().out.strip().splitlines()[-1]
    want = evaluate(home, tier="informative-short", episodes=1)
    assert line == want.summary_line()
    assert "% of bound" in line


def test_iqm_is_the_mean_of_the_middle_half() -> None:
    from auv_gym.benchmark.bootstrap import iqm

    x = np.random.default_rng(5).standard_normal(40) ** 3
    assert iqm(x) == pytest.approx(np.sort(x)[10:30].mean(), rel=1e-12)
    assert iqm(x) != pytest.approx(x.mean(), rel=1e-3)  # power: the tails are cut


def test_the_stratified_bootstrap_matches_the_t_interval_and_keeps_pairs() -> None:
    from auv_gym.benchmark.bootstrap import stratified_bootstrap, stratified_mean
    from auv_gym.benchmark.stats import stratified_halfwidth

    rng = np.random.default_rng(6)
    groups = [rng.normal(m, 1.0, 200) for m in (0.0, 3.0, 5.0)]
    ci = stratified_bootstrap(groups, stratified_mean, seed=0)
    t = stratified_halfwidth(groups)
    assert ci.value == pytest.approx(t.mean)
    assert (ci.high - ci.low) / 2 == pytest.approx(t.half_width, rel=0.15)
    assert ci == stratified_bootstrap(groups, stratified_mean, seed=0)  # seeded
    # rows of a (episodes, 2) stratum are redrawn whole: equal columns stay equal
    pairs = [np.stack([g, g], axis=1) for g in groups]
    diff = stratified_bootstrap(pairs, lambda gs: stratified_mean([x[:, 0] - x[:, 1] for x in gs]),
                                seed=1)  # fmt: skip
    assert diff == (0.0, 0.0, 0.0)


def test_references_built_per_mission_merge_into_the_shipped_file() -> None:
    from baselines.informative.suite import merge_references

    shipped = dict(load_informative_references("informative").content)
    parts = []
    for m in reversed(list(shipped["bound"])):  # any order of parts
        part = {k: v for k, v in shipped.items() if k not in ("sha256", "command")}
        part["agents"] = {a: {kind: {m: t[kind][m]} for kind in ("delivered", "reached")}
                          for a, t in shipped["agents"].items()}  # fmt: skip
        for key in ("bound", "plans", "calibration"):
            part[key] = {m: shipped[key][m]} if m in shipped[key] else {}
        part["strongest"] = "adaptive"  # a part's own choice is recomputed
        parts.append(part)
    merged = merge_references(parts)
    for key in ("agents", "bound", "plans", "strongest"):
        assert merged[key] == shipped[key], key
