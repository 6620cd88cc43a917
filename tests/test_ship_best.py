"""``auv-gym ship-best`` (:mod:`baselines.aggregate.ship_best`): the best seed per agent is chosen by its mean score over the
settings (checked by brute force on random tables), shipped with its record, and nothing
shipped is replaced without --force."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = [sys.executable, "-m", "baselines.cli", "ship-best"]


def write_per_seed(path: Path, rows: list[tuple[str, str, int, float]]) -> None:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["setting", "agent", "seed", "n_missions", "mean_score", "mean_mission_cost",
                    "best_seed"])  # fmt: skip
        for setting, agent, seed, score in rows:
            w.writerow([setting, agent, seed, 3, score, 80.0, False])
        w.writerow(["b", "HJB", 0, 3, 0.0, 80.0, False])  # built-in agents are skipped
        w.writerow(["b", "oracle", 0, 3, 1.0, 77.0, False])


def make_run(root: Path, name: str) -> None:
    (root / name).mkdir(parents=True)
    (root / name / "model.zip").write_bytes(f"zip of {name}".encode())
    (root / name / "model.json").write_text(json.dumps({"run": name, "seed": 1}))


def test_best_seed_is_the_brute_force_argmax_of_the_mean_over_settings() -> None:
    from baselines.aggregate import ship_best as mod

    rng = np.random.default_rng(0)
    for _ in range(200):
        n_seeds, n_set = int(rng.integers(1, 6)), int(rng.integers(1, 4))
        table = rng.integers(-3, 4, size=(n_seeds, n_set)) / 4.0  # ties happen
        seeds = {s: {f"set{j}": float(table[s, j]) for j in range(n_set)} for s in range(n_seeds)}
        means = table.mean(axis=1)
        want = int(np.flatnonzero(means == means.max())[0])  # the lowest seed among ties
        assert mod.best_seed(seeds) == want
    # Not the best on one setting only: seed 1 wins setting a, seed 0 the mean.
    assert mod.best_seed({0: {"a": 0.3, "b": 0.5}, 1: {"a": 0.4, "b": 0.1}}) == 0
    with pytest.raises(ValueError, match="different settings"):
        mod.best_seed({0: {"a": 0.3, "b": 0.5}, 1: {"a": 0.4}})


def test_ships_the_best_run_with_its_record_and_refuses_to_overwrite(tmp_path: Path) -> None:
    per_seed = tmp_path / "per_seed.csv"
    write_per_seed(per_seed, [
        ("b", "ppo-patch", 0, 0.24), ("d", "ppo-patch", 0, 0.30),
        ("b", "ppo-patch", 4, 0.45), ("d", "ppo-patch", 4, 0.39),
        ("b", "td3-paper", 0, -1.0), ("d", "td3-paper", 0, -0.1),
        ("b", "td3-paper", 2, -0.5), ("d", "td3-paper", 2, -0.2),
    ])  # fmt: skip
    seed0, others = tmp_path / "seed0", tmp_path / "multi"
    make_run(seed0, "ppo-patch-s0")
    make_run(others, "ppo-patch-s4")
    make_run(others, "td3-paper-s0")
    make_run(others, "td3-paper-s2")
    out = tmp_path / "best"
    cmd = [*SCRIPT, str(per_seed), str(seed0), str(others), "--out", str(out)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert (out / "ppo_patch.zip").read_bytes() == b"zip of ppo-patch-s4"
    assert (out / "td3_paper.zip").read_bytes() == b"zip of td3-paper-s2"
    rec = json.loads((out / "ppo_patch.json").read_text())
    assert rec["run"] == "ppo-patch-s4" and rec["selection"]["seed"] == 4
    assert rec["selection"]["scores"]["0"] == {"b": 0.24, "d": 0.30}
    assert sorted(p.name for p in out.iterdir()) == [
        "ppo_patch.json", "ppo_patch.zip", "td3_paper.json", "td3_paper.zip"
    ]  # fmt: skip

    (out / "td3_paper.zip").write_bytes(b"kept")
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "--force" in res.stderr
    assert (out / "td3_paper.zip").read_bytes() == b"kept"
    res = subprocess.run([*cmd, "--force"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and (out / "td3_paper.zip").read_bytes() == b"zip of td3-paper-s2"


@pytest.mark.parametrize(
    ("setup", "fragment"),
    [("missing_csv", "is not a file"), ("missing_run", "no td3-paper-s2/model.zip")],
)
def test_bad_input_is_one_line_and_status_2(setup: str, fragment: str, tmp_path: Path) -> None:
    per_seed = tmp_path / "per_seed.csv"
    if setup != "missing_csv":
        write_per_seed(per_seed, [("b", "td3-paper", 2, 0.1)])
    res = subprocess.run(
        [*SCRIPT, str(per_seed), str(tmp_path), "--out", str(tmp_path / "o")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and fragment in res.stderr
    assert not (tmp_path / "o").exists()


def test_the_shipped_best_models_are_the_best_seeds_of_the_shipped_results() -> None:
    """baselines/models/best holds one model per trained agent of results/multiseed, each
    the seed with the highest mean score over the settings (recomputed here with numpy),
    and each loads with its algorithm and acts on its preset's observation."""
    import gymnasium as gym
    from stable_baselines3 import PPO, SAC, TD3

    import auv_gym  # noqa: F401  (registers AUVWaypoint-v0)

    best = ROOT / "baselines" / "models" / "best"
    table: dict[str, dict[int, dict[str, float]]] = {}
    with open(ROOT / "results" / "multiseed" / "per_seed.csv", newline="") as fh:
        for row in csv.DictReader(fh):
            if "-" in row["agent"]:
                seeds = table.setdefault(row["agent"], {})
                seeds.setdefault(int(row["seed"]), {})[row["setting"]] = float(row["mean_score"])
    assert sorted(p.stem for p in best.glob("*.zip")) == sorted(
        a.replace("-", "_", 1) for a in table
    )
    classes = {"ppo": PPO, "sac": SAC, "td3": TD3}
    for agent, seeds in table.items():
        order = sorted(seeds)
        means = np.array([np.mean(list(seeds[s].values())) for s in order])
        want = order[int(np.argmax(means))]
        algo, preset = agent.split("-", 1)
        rec = json.loads((best / f"{algo}_{preset}.json").read_text())
        assert rec["selection"]["seed"] == want and rec["seed"] == want, agent
        assert rec["preset"] == preset and rec.get("algo", "ppo") == algo
        model = classes[algo].load(best / f"{algo}_{preset}.zip", device="cpu")
        env = gym.make("AUVWaypoint-v0", **rec["eval_env_kwargs"])
        obs, _ = env.reset(seed=0)
        assert model.observation_space.shape == obs.shape, agent
        action, _ = model.predict(obs, deterministic=True)
        assert env.action_space.contains(np.asarray(action, dtype=np.float32)), agent
