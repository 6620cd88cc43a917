"""The leaderboard: every shipped entry is valid for the installed suite, the page is the
one the entries generate, and the validator refuses each kind of bad entry."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import pytest

from baselines.cli import main
from baselines.leaderboard import (
    FIELDS,
    entries_from_results,
    entry_name,
    load_entries,
    render,
    validate_entry,
)

REPO = Path(__file__).resolve().parents[1]
ENTRIES = REPO / "results" / "leaderboard"
PAGE = REPO / "docs" / "LEADERBOARD.md"


def _entry(**kw: Any) -> dict[str, Any]:
    from auv_gym.benchmark import SUITE_VERSION

    base = {"agent": "me", "suite_version": SUITE_VERSION, "tier": "strong", "score": 0.5,
            "ci": [0.25, 0.75], "leg_score": 0.1, "leg_ci": [-0.2, 0.4], "seeds": [0, 1],
            "command": "auv-gym score me.zip --tier all --out me.json", "date": "2026-12-21"}  # fmt: skip
    return {**base, **kw}


def test_every_shipped_entry_is_valid_and_the_page_is_up_to_date() -> None:
    from auv_gym.benchmark import SUITE_VERSION, TIERS

    entries = load_entries(ENTRIES)
    raw = [json.loads(p.read_text()) for p in sorted(ENTRIES.glob("*.json"))]
    assert len(entries) == len(raw) and all(e["suite_version"] == SUITE_VERSION for e in raw)
    for path, entry in zip(sorted(ENTRIES.glob("*.json")), entries, strict=True):
        assert path.name == entry_name(entry)
    agents = {e["agent"] for e in entries}
    assert {"HJB", "heading-law", "PPO-patch_strong"} <= agents  # the shipped agents
    hjb = [e for e in entries if e["agent"] == "HJB"]
    assert sorted(e["tier"] for e in hjb) == sorted(TIERS)
    assert all(e["score"] == 0.0 and e["leg_score"] == 0.0 for e in hjb)  # the reference
    assert PAGE.read_text(encoding="utf-8") == render(entries), "run auv-gym leaderboard"


BAD: list[tuple[str, dict[str, Any], str]] = [
    ("old suite", {"suite_version": "waypoint-v0"}, "suite_version"),
    ("unknown tier", {"tier": "windy"}, "tier"),
    ("NaN score", {"score": math.nan}, "score"),
    ("string score", {"score": "0.5"}, "score"),
    ("bool score", {"score": True}, "score"),
    ("inverted ci", {"ci": [0.75, 0.25]}, "ci"),
    ("ci of one number", {"ci": [0.5]}, "ci"),
    ("infinite leg ci", {"leg_ci": [-math.inf, 1.0]}, "leg_ci"),
    ("negative seed", {"seeds": [-1]}, "seeds"),
    ("bool seed", {"seeds": [True]}, "seeds"),
    ("seeds not a list", {"seeds": 0}, "seeds"),
    ("empty agent", {"agent": " "}, "agent"),
    ("not a score command", {"command": "python my_eval.py"}, "command"),
    ("a partial suite", {"command": "auv-gym score x.zip --episodes 4"}, "whole suite"),
    ("another seed", {"command": "auv-gym score x.zip --seed=3"}, "whole suite"),
    ("date with time", {"date": "2026-12-21T10:00:00Z"}, "date"),
]


@pytest.mark.parametrize(("name", "change", "field"), BAD, ids=[b[0] for b in BAD])
def test_a_bad_entry_is_refused_naming_the_field(
    name: str, change: dict[str, Any], field: str
) -> None:
    validate_entry(_entry())  # the base entry is valid
    with pytest.raises(ValueError, match=field):
        validate_entry(_entry(**change), name)


def test_missing_and_unknown_fields_and_duplicates_are_refused(tmp_path: Path) -> None:
    for f in FIELDS:
        entry = _entry()
        del entry[f]
        with pytest.raises(ValueError, match=f"missing fields \\['{f}'\\]"):
            validate_entry(entry)
    with pytest.raises(ValueError, match="unknown fields \\['n'\\]"):
        validate_entry(_entry(n=3))
    (tmp_path / "a.json").write_text(json.dumps(_entry()))
    (tmp_path / "b.json").write_text(json.dumps(_entry(score=0.6)))
    with pytest.raises(ValueError, match="also in a.json"):
        load_entries(tmp_path)
    (tmp_path / "b.json").write_text("{ damaged")
    with pytest.raises(ValueError, match="b.json: not valid JSON"):
        load_entries(tmp_path)


def test_the_page_ranks_each_tier_by_score() -> None:
    entries = [_entry(agent="low", score=-0.5, ci=[-0.7, -0.3]), _entry(agent="high"),
               _entry(agent="calm one", tier="calm", score=2.0, ci=[1.0, 3.0])]  # fmt: skip
    text = render([validate_entry(e) for e in entries])
    rows = [ln for ln in text.splitlines() if ln.startswith("| ") and ln[2].isdigit()]
    assert [r.split(" | ")[1] for r in rows] == ["calm one", "high", "low"]
    assert text.index("## calm") < text.index("## strong") and "## noisy" not in text
    assert "| 1 | high | 0.500 [0.250, 0.750] | 0.100 [-0.200, 0.400] | 0, 1 |" in text


def _results_doc() -> dict[str, Any]:
    return {"suite_version": _entry()["suite_version"], "agent": "ppo_x", "training_seed": 4,
            "command": "auv-gym score ppo_x.zip --tier all --out r.json",
            "date": "2026-12-21T15:00:00Z",
            "results": {"calm": {"score": 0.25, "ci": [0.0, 0.5], "leg_score": 0.1,
                                 "leg_ci": [0.0, 0.2], "cost": 9.0}}}  # fmt: skip


def test_entries_from_score_results_and_the_command(tmp_path: Path) -> None:
    doc = _results_doc()
    (entry,) = entries_from_results(doc, agent="PPO-x")
    assert entry == validate_entry(_entry(
        agent="PPO-x", tier="calm", score=0.25, ci=[0.0, 0.5], leg_score=0.1, leg_ci=[0.0, 0.2],
        seeds=[4], command="auv-gym score ppo_x.zip --tier all", date="2026-12-21"))  # fmt: skip
    assert entry_name(entry) == "PPO-x.calm.json"
    assert entry_name({"agent": "best/ppo x", "tier": "noisy"}) == "best-ppo-x.noisy.json"
    broken = copy.deepcopy(doc)
    del broken["results"]["calm"]["leg_ci"]
    with pytest.raises(ValueError, match="not the results of auv-gym score"):
        entries_from_results(broken)
    res, entries, page = tmp_path / "r.json", tmp_path / "entries", tmp_path / "LB.md"
    res.write_text(json.dumps(doc))
    argv = ["leaderboard", "--entries", str(entries), "--out", str(page)]
    main([*argv, "--add", str(res), "--agent", "PPO-x"])
    assert [p.name for p in entries.iterdir()] == ["PPO-x.calm.json"]
    assert page.read_text() == render(load_entries(entries))
    main([*argv, "--check"])  # up to date: returns
    with pytest.raises(SystemExit) as exc:  # an existing entry is kept without --force
        main([*argv, "--add", str(res), "--agent", "PPO-x"])
    assert exc.value.code == 2
    page.write_text(page.read_text() + "edited by hand\n")
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--check"])
    assert exc.value.code == 1
