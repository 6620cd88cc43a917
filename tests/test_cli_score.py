"""``auv-gym score`` / ``auv-gym evaluate`` (the suite) / ``auv-gym suite``: a policy from a
module, a file or an SB3 zip is scored on the suite exactly as
:func:`auv_gym.benchmark.evaluate` scores it; one summary line per tier; bad POLICY and an
existing ``--out`` are one line on stderr, exit 2, nothing written."""

from __future__ import annotations

import json
import re
import shutil
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from baselines.cli import main

MODELS = Path(__file__).resolve().parents[1] / "baselines" / "models"
#: Episodes per tier in these tests (the CLI passes them to the suite's evaluate).
EPISODES = 4
LINE = re.compile(
    r"^(?P<tier>\w+): score (?P<s>-?\d+\.\d{3}) \[(?P<lo>-?[\d.]+|-?inf), (?P<hi>-?[\d.]+|-?inf)\], "
    r"leg (?P<leg>-?\d+\.\d{3}) \[\S+, \S+\], reached (?P<r>\d+\.\d) %, cost (?P<c>\d+\.\d{2})$"
)

POLICY_MODULE = '''
import numpy as np

from auv_gym.benchmark import tier_config
from auv_gym.hjb import HJBConfig
from baselines.hjb_agent import HJBAgent

_BLIND = {}


def blind(obs):
    """The blind HJB law of the calm tier, as a plain callable on a batch."""
    if not _BLIND:
        _BLIND[0] = HJBAgent.from_config(HJBConfig.from_env_config(tier_config("calm")))
    return _BLIND[0].predict(obs, deterministic=True)[0]


def pursuit(obs):
    return np.clip(3.0 * obs[:, 1], -1.0, 1.0)


def slow_pursuit(obs):
    return np.clip(0.5 * obs[:, 1], -1.0, 1.0)


NOT_A_POLICY = 3
'''


@pytest.fixture()
def policy_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    path = tmp_path / "my_policies.py"
    path.write_text(POLICY_MODULE)
    monkeypatch.chdir(tmp_path)  # `my_policies:...` is imported from the working folder
    monkeypatch.syspath_prepend(str(tmp_path))
    yield path
    sys.modules.pop("my_policies", None)


def _score(argv: list[str], capsys: pytest.CaptureFixture[str]) -> dict[str, dict[str, float]]:
    main(["score", *argv, "--episodes", str(EPISODES)])
    lines = capsys.readouterr().out.strip().splitlines()
    parsed = {}
    for line in lines:
        m = LINE.match(line)
        assert m, f"not a summary line: {line!r}"
        parsed[m["tier"]] = {k: float(v) for k, v in m.groupdict().items() if k != "tier"}
    return parsed


def test_a_module_callable_is_scored_on_every_tier_with_one_line_each(
    policy_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from my_policies import pursuit  # type: ignore[import-not-found]

    from auv_gym.benchmark import TIERS, evaluate

    got = _score(["my_policies:pursuit", "--tier", "all"], capsys)
    assert list(got) == list(TIERS)  # four lines, in the suite's order
    for tier in ("calm", "strong"):  # the CLI runs the suite's own evaluation, unchanged
        ref = evaluate(pursuit, tier=tier, episodes=EPISODES)
        assert got[tier]["s"] == pytest.approx(ref.score, abs=5e-4)
        assert got[tier]["c"] == pytest.approx(ref.cost, abs=5e-3)
    weak = _score(["my_policies:slow_pursuit", "--tier", "calm"], capsys)
    assert weak["calm"]["c"] != got["calm"]["c"]  # a different policy is told apart


def test_the_blind_law_as_a_file_callable_scores_zero(
    policy_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The references are the blind law's own costs on the same episodes, so the blind law
    scores exactly 0 through ``path/file.py:callable`` (a wrong tier or observation would
    not), and the heading law, on the same episodes, does not."""
    blind = _score([f"{policy_file}:blind", "--tier", "calm"], capsys)["calm"]
    assert blind["s"] == 0.0 and blind["leg"] == 0.0
    other = _score([f"{policy_file}:pursuit", "--tier", "calm"], capsys)["calm"]
    assert other["c"] != blind["c"]


def test_an_sb3_zip_takes_its_observation_from_its_training_record(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from stable_baselines3 import PPO

    from auv_gym.benchmark import evaluate

    out = tmp_path / "res.json"
    got = _score([str(MODELS / "ppo_extended.zip"), "--tier", "currents", "--out", str(out)],
                 capsys)["currents"]  # fmt: skip
    model = PPO.load(str(MODELS / "ppo_extended.zip"), device="cpu")
    ref = evaluate(model, tier="currents", obs_mode="extended", episodes=EPISODES)
    doc = json.loads(out.read_text())
    assert doc["obs_mode"] == "extended" and doc["training_seed"] == 0
    assert doc["results"]["currents"]["score"] == pytest.approx(ref.score, rel=1e-12)
    assert got["s"] == pytest.approx(ref.score, abs=5e-4)
    # Without its record, a patch model's observation cannot be inferred: refused.
    bare = tmp_path / "bare" / "ppo_patch.zip"
    bare.parent.mkdir()
    shutil.copy(MODELS / "ppo_patch.zip", bare)
    with pytest.raises(SystemExit) as exc:
        main(["score", str(bare), "--tier", "calm", "--episodes", str(EPISODES)])
    err = capsys.readouterr().err.strip()
    assert exc.value.code == 2 and len(err.splitlines()) == 1 and "obs_mode" in err


def _bad_inputs(root: Path) -> list[tuple[list[str], str]]:
    (root / "empty.zip").write_bytes(b"")
    (root / "corrupt.zip").write_bytes(b"PK\x03\x04 not really a zip")
    return [
        ([str(root / "missing.zip")], "no model file"),
        ([str(root / "empty.zip")], "empty.zip"),
        ([str(root / "corrupt.zip")], "corrupt.zip"),
        (["no_such_module_xyz:policy"], "no_such_module_xyz"),
        (["my_policies:nope"], "no attribute 'nope'"),
        (["my_policies:NOT_A_POLICY"], "not a callable"),
        ([str(root / "nofile.py") + ":policy"], "nofile.py"),
        (["justaname"], "not a model .zip"),
        (["my_policies:pursuit", "--tier", "windy"], "unknown tier 'windy'"),
        (["my_policies:pursuit", "--tier", "calm,a"], "twice"),
        (["my_policies:pursuit", "--out", str(root / "x.txt")], ".json"),
        (["my_policies:pursuit", "--episodes", "0"], "--episodes"),
        ([str(MODELS / "ppo_paper.zip"), "--obs-mode", "extended"], "--obs-mode"),
    ]


def test_bad_policies_are_one_line_and_exit_2(
    policy_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    failures = []
    for argv, fragment in _bad_inputs(policy_file.parent):
        capsys.readouterr()
        with pytest.raises(SystemExit) as exc:
            main(["score", *argv])
        err = capsys.readouterr().err.strip()
        ok = (exc.value.code == 2 and len(err.splitlines()) == 1
              and err.startswith("auv-gym score: error:") and fragment in err)  # fmt: skip
        if not ok:
            failures.append(f"{argv}: code {exc.value.code}, stderr {err!r}")
    assert not failures, "\n".join(failures)


def test_out_is_not_replaced_without_force(
    policy_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = policy_file.parent / "scores.json"
    out.write_text("keep me")
    argv = ["score", "my_policies:pursuit", "--tier", "calm", "--episodes", str(EPISODES),
            "--out", str(out)]  # fmt: skip
    with pytest.raises(SystemExit) as exc:  # refused before any work
        main(argv)
    err = capsys.readouterr().err.strip()
    assert exc.value.code == 2 and "--force" in err and len(err.splitlines()) == 1
    assert out.read_text() == "keep me"
    main([*argv, "--force"])
    doc = json.loads(out.read_text())
    assert doc["suite_version"] == "waypoint-v1" and list(doc["results"]) == ["calm"]
    assert doc["command"].startswith("auv-gym score my_policies:pursuit")
    assert not list(out.parent.glob(".*.tmp"))  # atomic: no temporary file left


def test_evaluate_scores_agents_on_the_suite_and_needs_full_for_the_full_options(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "suite"
    argv = ["evaluate", "--agents", "HJB,heading-law", "--settings", "calm", "--episodes",
            str(EPISODES), "--out", str(out), "--quiet"]  # fmt: skip
    main(argv)
    text = capsys.readouterr().out
    assert len(text.strip().splitlines()) < 15  # a short summary
    rows = (out / "suite.csv").read_text().splitlines()
    assert len(rows) == 3 and rows[0].startswith("agent,tier,suite_version")
    doc = json.loads((out / "suite.json").read_text())
    hjb, law = doc["results"]["HJB"]["calm"], doc["results"]["heading-law"]["calm"]
    assert hjb["score"] == 0.0 and np.isfinite(law["score"]) and law["cost"] != hjb["cost"]
    main([*argv[:-3], "--out", str(tmp_path / "serial"), "--quiet", "--workers", "1"])
    serial = (tmp_path / "serial" / "suite.csv").read_text()
    assert serial == (out / "suite.csv").read_text()  # the same results in one process
    for bad, fragment in ((argv, "--force"), ([*argv[:-3], "--random", "3"], "--full"),
                          (["evaluate", "--agents", "oracle", "--out", str(tmp_path / "o")],
                           "--full")):  # fmt: skip
        with pytest.raises(SystemExit) as exc:
            main(bad)
        err = capsys.readouterr().err.strip()
        assert exc.value.code == 2 and fragment in err and len(err.splitlines()) == 1


def test_suite_info_names_every_tier(capsys: pytest.CaptureFixture[str]) -> None:
    from auv_gym.benchmark import SUITE_VERSION, TIERS, load_references, load_suite

    main(["suite", "info"])
    lines = capsys.readouterr().out.strip().splitlines()
    assert SUITE_VERSION in lines[0] and len(lines) == 1 + len(TIERS)
    suite = load_suite()
    for tier, line in zip(TIERS, lines[1:], strict=True):
        assert (
            line.strip().startswith(f"{tier} (") and f"{len(suite.missions[tier])} missions" in line
        )
        assert line.endswith(f"references sha256 {load_references(tier).sha256[:16]}")


def test_scoring_a_callable_from_the_command_line_needs_no_torch(
    policy_file: Path, tmp_path: Path
) -> None:
    """On the core install: the CLI scores a callable with torch, SB3, numba, matplotlib
    blocked, a model zip is one line naming the learn extra, and the main job scores the
    laws and says why the models are left out."""
    from test_core_install import run_blocked

    out = run_blocked(
        f"""
        import io, json, contextlib, sys
        from baselines.cli import main
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            main(["score", "{policy_file}:pursuit", "--tier", "calm", "--episodes", "2"])
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            try:
                main(["score", "{MODELS / "ppo_paper.zip"}", "--tier", "calm"])
            except SystemExit as exc:
                code = exc.code
        note = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(note):
            main(["evaluate", "--settings", "calm", "--episodes", "2", "--quiet",
                  "--out", "{tmp_path / "suite"}"])
        rows = open("{tmp_path / "suite" / "suite.csv"}").read().splitlines()
        print(json.dumps({{"lines": buf.getvalue().splitlines(), "code": code, "rows": rows,
                          "err": err.getvalue().splitlines(), "note": note.getvalue(),
                          "torch": "torch" in sys.modules}}))
        """,
        tmp_path,
    )
    assert len(out["lines"]) == 1 and str(out["lines"][0]).startswith("calm: score ")
    assert out["code"] == 2 and len(out["err"]) == 1 and "learn" in str(out["err"][0])
    assert out["torch"] is False
    # The main job without the learn extra: the two laws, the models left out with a note.
    assert [r.split(",")[0] for r in out["rows"]] == ["agent", "HJB", "heading-law"]
    assert "learn" in str(out["note"]) and len(str(out["note"]).splitlines()) == 1


def test_a_policy_that_raises_is_one_line_naming_it_and_exit_2(tmp_path: Path) -> None:
    import os
    import subprocess

    (tmp_path / "kpol.py").write_text('def act(obs):\n    raise KeyError("boom")\n')
    env = {**os.environ, "PYTHONPATH": str(MODELS.parents[1])}
    env.pop("AUV_GYM_DEBUG", None)
    argv = [sys.executable, "-m", "baselines.cli", "score", "kpol.py:act", "--tier", "calm",
            "--episodes", "1"]  # fmt: skip
    res = subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    errors = [ln for ln in res.stderr.splitlines() if "error" in ln or "Traceback" in ln]
    assert res.returncode == 2 and len(errors) == 1, res.stderr[-800:]
    assert errors[0].startswith("auv-gym score: error: policy kpol.py:act raised KeyError: 'boom'")
    debug = subprocess.run(argv, cwd=tmp_path, env={**env, "AUV_GYM_DEBUG": "1"},
                           capture_output=True, text=True, timeout=120)  # fmt: skip
    assert debug.returncode != 0 and "Traceback" in debug.stderr and "boom" in debug.stderr
