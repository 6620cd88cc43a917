"""The learned agents of ``AUVInformative-v0`` (issue 19): the training-only shaping, the
hyperparameter entries, the scoring statistics, and the shipped model's recorded numbers."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import VecMonitor  # noqa: E402

from baselines.informative.learned import PolicyAgent, score, seed_statistics  # noqa: E402
from baselines.sb3_vec import NativeVecEnv  # noqa: E402
from baselines.training.hyperparams import load_hyperparams  # noqa: E402
from baselines.training.shaping import DistanceShaping, RandomBackground  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
HP = ROOT / "baselines" / "hyperparams"
SHIPPED = ROOT / "baselines" / "models" / "informative" / "ppo_informative.zip"
LEARNED = ROOT / "results" / "informative" / "learned" / "learned.json"


def discounted_shaping(raw: Any, env: Any, n: int, gamma: float) -> np.ndarray:
    """Fly ``env`` (a shaping wrapper over ``raw``) with seeded random actions until every
    sub-env's first episode ends; per sub-env the discounted sum of shaped minus raw reward
    (the raw rewards read from ``raw.step_wait`` itself)."""
    rng = np.random.default_rng(0)
    acc, disc, done = np.zeros(n), np.ones(n), np.zeros(n, dtype=bool)
    orig = raw.step_wait
    captured: dict[str, np.ndarray] = {}

    def spy() -> tuple:
        out = orig()
        captured["raw"] = np.asarray(out[1], dtype=np.float64)
        return out

    raw.step_wait = spy
    while not done.all():
        _, shaped, dones, _ = env.step(rng.uniform(-1, 1, (n, 1)).astype(np.float32))
        live = ~done
        acc[live] += disc[live] * (shaped[live] - captured["raw"][live])
        disc *= gamma
        done |= dones
    return acc


def _episode_sums(gamma: float, weight: float, n: int = 3) -> tuple[list[float], list[float]]:
    """Run random actions until every sub-env finished one episode; per sub-env the
    discounted sum of (shaped - raw) reward over its first episode, and ``w r(s_0)``."""
    raw = VecMonitor(NativeVecEnv.make(n, "AUVInformative-v0", field="random", dt=0.5))
    raw.seed(3)
    env = DistanceShaping(raw, distance_weight=weight, gamma=gamma)
    obs = env.reset()
    r0 = weight * obs[:, 0].astype(np.float64)
    acc = discounted_shaping(raw, env, n, gamma)
    return acc.tolist(), r0.tolist()


@pytest.mark.parametrize("gamma", [1.0, 0.99])
def test_distance_shaping_telescopes_to_the_start_potential(gamma: float) -> None:
    # sum_t gamma^t (gamma Phi(s_t+1) - Phi(s_t)) = -Phi(s_0) = w r_0 when Phi(terminal) = 0:
    # the shaping adds a constant per episode (policy invariance). Without zeroing the
    # terminal potential, or with the sign flipped, the sum is w (r_0 - gamma^T r_T) or
    # -w r_0 instead (off by >= 0.1 here).
    sums, start = _episode_sums(gamma, weight=2.0)
    assert np.allclose(sums, start, rtol=1e-4, atol=1e-4)
    assert min(start) > 1.0  # endpoints >= 1 apart: a non-trivial check


def test_zero_weight_shaping_leaves_the_rewards_unchanged() -> None:
    sums, _ = _episode_sums(1.0, weight=0.0, n=2)
    assert sums == [0.0, 0.0]


def test_random_background_pays_each_site_shows_it_and_takes_it_back_on_failure() -> None:
    # The wrapped env is the env on the field R + b: per sub-env, over its first episode,
    # the reward paid before the last step exceeds the env's by b x (sites added so far,
    # counted here from the env's own count step by step); a failed episode's extra sums
    # to 0 (never taking it back leaves b x sites > 0), a reached one keeps it. The patch
    # shows b more where the env's patch is > 0 and the map b x the share of unmeasured
    # water cells per block (recomputed from the env's public remaining-information
    # raster with a plain reshape mean). Random actions at dt = 0.5 fail mostly.
    n = 6
    raw = VecMonitor(NativeVecEnv.make(n, "AUVInformative-v0", field="random", dt=0.5))
    raw.seed(5)
    env = RandomBackground(raw, max_background=0.2, seed=1)
    native = raw.venv.venv
    cfg = native.config
    k2, g, blk = cfg.patch_size**2, cfg.map_size, cfg.map_block
    orig_wait = raw.step_wait
    captured: dict[str, np.ndarray] = {}

    def spy() -> tuple:
        out = orig_wait()
        captured["raw"] = np.asarray(out[1], dtype=np.float64)
        captured["obs"] = np.array(out[0], copy=True)
        return out

    def check_obs(obs: np.ndarray, plain: np.ndarray, b: np.ndarray) -> None:
        p0, p1 = 9, 9 + k2
        want = plain[:, p0:p1] + np.where(plain[:, p0:p1] > 0, b[:, None], 0.0)
        assert np.allclose(obs[:, p0:p1], want, atol=1e-6)
        fresh = (native.remaining_information() > 0).reshape(n, g, blk, g, blk).mean(axis=(2, 4))
        want = plain[:, p1:] + b[:, None] * fresh.reshape(n, -1)
        assert np.allclose(obs[:, p1:], want, atol=1e-5)
        assert np.array_equal(obs[:, :9], plain[:, :9])

    first = env.reset()
    b = env._b.copy()
    assert np.all((b > 0) & (b < 0.2)) and np.unique(b).size == n
    check_obs(first, raw.venv.venv.core.observe(), b)
    raw.step_wait = spy  # type: ignore[method-assign]
    core = native.core
    rng = np.random.default_rng(0)
    paid, sites, done = np.zeros(n), np.zeros(n), np.zeros(n, dtype=bool)
    last, ends, checked = core.count.copy(), [""] * n, 0
    while not done.all():
        obs, wrapped, dones, infos = env.step(rng.uniform(-1, 1, (n, 1)).astype(np.float32))
        check_obs(obs, captured["obs"], env._b)
        extra = wrapped - captured["raw"]
        for i in np.flatnonzero(~done):
            if dones[i]:
                ends[i] = infos[i]["reason"]
                total = paid[i] + extra[i]
                assert total == pytest.approx(0.0 if ends[i] != "reached" else paid[i], abs=1e-5)
            else:
                sites[i] += core.count[i] - last[i]
                paid[i] += extra[i]
                assert paid[i] == pytest.approx(b[i] * sites[i], rel=1e-5, abs=1e-6)
                checked += 1
        last = core.count.copy()
        done |= dones
    assert sites.max() >= 2 and checked > 10
    assert any(e != "reached" for e in ends)


def test_the_eval_env_has_the_training_env_wrapper_layout() -> None:
    # SB3's EvalCallback syncs VecNormalize by walking both wrapper chains in step: a
    # training env with one wrapper more (RandomBackground) fails it at the first eval.
    from baselines.training.envs import make_eval_env, make_train_env

    def chain(env: object) -> list[str]:
        out = []
        while hasattr(env, "venv"):
            out.append(type(env).__name__)
            env = env.venv
        return out

    kw = {"field": "random", "dt": 0.5}
    train = make_train_env(kw, 2, 0, normalize_reward=True, env_id="AUVInformative-v0",
                           shaping={"distance_weight": 1.0, "background": 0.1})  # fmt: skip
    ev = make_eval_env(kw, 2, 0, env_id="AUVInformative-v0", shaped=True, background=True)
    want = ["VecNormalize", "RandomBackground", "DistanceShaping", "VecMonitor", "NativeVecEnv"]
    assert chain(train) == chain(ev) == want
    ev.reset()
    obs, rew, _, _ = ev.step(np.zeros((2, 1), dtype=np.float32))
    assert np.array_equal(obs, ev.venv.venv.venv.venv.venv.core.observe())


def test_the_informative_entries_load_and_bad_shaping_is_refused(tmp_path: Path) -> None:
    ppo = load_hyperparams("informative", HP / "informative_ppo.yml", algo="ppo")
    sac = load_hyperparams("informative", HP / "informative_sac.yml", algo="sac")
    for hp in (ppo, sac):
        assert hp.env_id == "AUVInformative-v0" and hp.env_kwargs["field"] == "random"
        assert hp.shaping == {"distance_weight": 1.0, "background": 0.15}
    assert load_hyperparams("paper", algo="ppo").env_id == "AUVWaypoint-v0"
    text = (HP / "informative_ppo.yml").read_text(encoding="utf-8")
    for old, new, match in (
        ("distance_weight: 1.0", "distance_weight: -1", "distance_weight"),
        ("distance_weight: 1.0", "weight: 1.0", "shaping"),
        ("background: 0.15", "background: -0.1", "background"),
        ("env_id: AUVInformative-v0", "env_id: AUVNope-v0", "env_id"),
        ("dt: 0.2", "time_budget: -3", "time_budget"),
    ):
        bad = tmp_path / "bad.yml"
        bad.write_text(text.replace(old, new), encoding="utf-8")
        with pytest.raises(ValueError, match=match):
            load_hyperparams("informative", bad, algo="ppo")


def test_score_and_the_iqm_against_an_independent_trimmed_mean() -> None:
    from scipy.stats import trim_mean

    assert score(4.0, 4.0, 9.0) == 0.0 and score(9.0, 4.0, 9.0) == 1.0
    with pytest.raises(ValueError, match="best"):
        score(1.0, 3.0, 3.0)
    x = np.random.default_rng(1).normal(size=(5, 3))
    st = seed_statistics(x, np.zeros((1, 3)), reps=200)
    assert st["iqm"]["estimate"] == pytest.approx(trim_mean(x.ravel(), 0.25))
    lo, hi = st["iqm"]["ci"]
    assert lo <= st["iqm"]["estimate"] <= hi
    assert st["p_better_than_reference"]["estimate"] == pytest.approx(np.mean(x > 0))


def test_policy_agent_clips_and_shapes_the_action() -> None:
    class Env:
        num_envs = 2

    agent = PolicyAgent(lambda o: np.array([3.0, -0.5]))
    assert agent.act(Env(), None).tolist() == [[1.0], [-0.5]]
    with pytest.raises(TypeError, match="policy"):
        PolicyAgent(3)


def test_the_shipped_model_reproduces_its_recorded_episodes() -> None:
    # The shipped PPO seed on the suite's first mission of its tier, its first 3 episodes
    # (the suite's seeds, as in learned.json): the delivered information and the end
    # reason of each equal the recorded ones (a wrong model, observation or seed changes
    # them), and the record's mean is the mean of its own episodes.
    from stable_baselines3 import PPO

    from auv_gym.benchmark.informative_suite import (
        INFORMATIVE_VERSION,
        load_informative_suite,
        run_mission,
    )

    record = json.loads(SHIPPED.with_suffix(".json").read_text(encoding="utf-8"))
    learned = json.loads(LEARNED.read_text(encoding="utf-8"))
    assert learned["suite_version"] == record["selection"]["suite_version"] == INFORMATIVE_VERSION
    tier = load_informative_suite()[0][learned["tier"]]
    mission = tier.missions[0]
    run = next(r for r in learned["runs"] if r["kind"] == "ppo" and r["seed"] == record["seed"])
    ep = run["missions"][mission.name]
    assert record["selection"]["missions"][mission.name]["delivered_mean"] == ep["delivered_mean"]
    assert np.mean(ep["delivered"]) == pytest.approx(ep["delivered_mean"])
    model = PPO.load(str(SHIPPED), device="cpu")
    assert model.observation_space.shape == (346,)
    agent = PolicyAgent(model)
    rec = run_mission(agent.act, tier.config, mission, list(tier.seeds[:3]))
    assert rec["delivered"].tolist() == pytest.approx(ep["delivered"][:3], abs=1e-6)
    assert [str(x) for x in rec["reason"]] == ep["reason"][:3]
