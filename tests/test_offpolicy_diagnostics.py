"""The off-policy diagnostics (baselines.training.diagnostics): Monte Carlo returns against
brute force and closed forms, the replay buffer's chronological order across its wrap, the
action gap of a known critic, and the callback on a real SAC run."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer

from baselines.training import load_hyperparams, make_model, make_train_env
from baselines.training.diagnostics import (
    OffPolicyDiagnostics,
    _critic_q,
    action_gap,
    buffer_columns,
    buffer_order,
    discounted_returns,
    episode_ends,
    monte_carlo_targets,
)


def brute_returns(rewards, dones, gamma, tail):
    """Return-to-go by the definition: sum over the rest of the episode, then the tail."""
    out = np.full(len(rewards), np.nan)
    for t in range(len(rewards)):
        g, k = 0.0, t
        while k < len(rewards):
            g += gamma ** (k - t) * rewards[k]
            if dones[k]:
                out[t] = g + gamma ** (k - t + 1) * tail[k]
                break
            k += 1
    return out


@pytest.mark.parametrize("seed", range(5))
def test_discounted_returns_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    n = 60
    rewards, dones = rng.normal(size=n), rng.random(n) < 0.15
    tail = rng.normal(size=n) * 10
    g, complete = discounted_returns(rewards, dones, 0.9, tail)
    ref = brute_returns(rewards, dones, 0.9, tail)
    np.testing.assert_array_equal(complete, ~np.isnan(ref))
    np.testing.assert_allclose(g[complete], ref[complete], rtol=1e-12)
    # the trailing, unfinished episode has no return
    last = np.flatnonzero(dones)
    assert np.isnan(g[last[-1] + 1 :]).all() if last.size else np.isnan(g).all()


def test_episode_ends():
    dones = np.array([0, 0, 1, 0, 1, 0, 0], dtype=bool)
    np.testing.assert_array_equal(episode_ends(dones), [2, 2, 2, 4, 4, -1, -1])


def test_monte_carlo_closed_forms():
    """A constant reward c: a terminated episode of L steps has G_t = c (1 - g^(L-t)) / (1 - g);
    a truncated one, continued for ever, c / (1 - g) at every step."""
    gamma, c = 0.99, -0.05
    dones = np.zeros(30, dtype=bool)
    timeouts = np.zeros(30, dtype=bool)
    dones[[9, 24]] = True
    timeouts[24] = True
    col = {"rewards": np.full(30, c), "dones": dones, "timeouts": timeouts}
    mc = monte_carlo_targets(col, gamma)
    left = 10 - np.arange(10)
    np.testing.assert_allclose(mc["G"][:10], c * (1 - gamma**left) / (1 - gamma), rtol=1e-12)
    np.testing.assert_allclose(mc["G"][10:25], c / (1 - gamma), rtol=1e-12)
    assert mc["terminated"][:10].all() and not mc["terminated"][10:].any()
    assert mc["truncated"][10:25].all() and not mc["truncated"][:10].any()
    assert not mc["complete"][25:].any()
    np.testing.assert_array_equal(mc["steps_left"][:10], 9 - np.arange(10))


@pytest.mark.parametrize("n_rows", [7, 10, 23])
def test_buffer_columns_are_chronological_across_the_wrap(n_rows):
    size, n_envs = 10, 3
    buf = ReplayBuffer(size * n_envs, spaces.Box(-1, 1, (2,)), spaces.Box(-1, 1, (1,)),
                       n_envs=n_envs, handle_timeout_termination=True)  # fmt: skip
    for t in range(n_rows):
        obs = np.full((n_envs, 2), t, dtype=np.float32) + np.arange(n_envs)[:, None] / 10
        done = np.array([t % 4 == 3] * n_envs)
        infos = [{"TimeLimit.truncated": bool(t % 8 == 7)} for _ in range(n_envs)]
        buf.add(obs, obs, np.zeros((n_envs, 1)), np.full(n_envs, float(t)), done, infos)
    cols = buffer_columns(buf, window=6)
    first = max(n_rows - size, 0)
    expect = np.arange(first, n_rows)[-6:]
    for e, col in enumerate(cols):
        np.testing.assert_array_equal(col["rewards"], expect)
        np.testing.assert_allclose(col["obs"][:, 0], expect + e / 10, rtol=1e-6)
        np.testing.assert_array_equal(col["dones"], expect % 4 == 3)
        np.testing.assert_array_equal(col["timeouts"], expect % 8 == 7)
    np.testing.assert_array_equal(buffer_order(3, True, 5), [3, 4, 0, 1, 2])


class _Critic:
    """Q_1 = -(a - s0)^2 and Q_2 = -(a - k s0)^2 + d (twins of a known shape)."""

    def __init__(self, k: float, d: float) -> None:
        self.k, self.d = k, d

    def __call__(self, x, a):
        return (-((a - x[:, :1]) ** 2), -((a - self.k * x[:, :1]) ** 2) + self.d)


def test_action_gap_of_a_known_critic():
    s0 = np.array([-0.8, -0.3, 0.5, 1.0], dtype=np.float32)
    obs = np.stack([s0, np.zeros(4, np.float32)], axis=1)
    same = action_gap(SimpleNamespace(critic=_Critic(1.0, 0.0)), obs)
    # max over [-1, 1] of -(a - s0)^2 is 0 (s0 is on the grid), min is -(1 + |s0|)^2
    assert same["q_gap"] == pytest.approx(np.mean((1 + np.abs(s0)) ** 2), rel=1e-6)
    assert same["head_spread"] == pytest.approx(0.0, abs=1e-7)
    assert same["rank_agree"] == 1.0
    flipped = action_gap(SimpleNamespace(critic=_Critic(-1.0, 0.5)), obs)
    assert flipped["rank_agree"] == 0.0  # every s0 != 0: the heads prefer opposite turns
    assert flipped["head_spread"] > 0.5


def test_callback_on_a_sac_run(tmp_path):
    hp = load_hyperparams("extended", algo="sac")
    # no current bank to build (cheap); 40-step episodes: many truncations
    env_kw = {**hp.env_kwargs, "current_model": "none", "max_time": 2.0}
    hp = type(hp)(**{**hp.to_dict(), "env_kwargs": env_kw, "n_envs": 2,
                     "algo_kwargs": {**hp.algo_kwargs, "learning_starts": 100, "batch_size": 32,
                                     "policy_kwargs": {"net_arch": [16]}}})  # fmt: skip
    env = make_train_env(hp.env_kwargs, 2, 0, gamma=hp.gamma)
    model = make_model(hp, env, 0)
    diag = OffPolicyDiagnostics(200, tmp_path / "d.csv", window=1000, sample=64)
    model.learn(400, callback=diag)
    assert [r["timesteps"] for r in diag.rows] == [200.0, 400.0]
    assert diag.rows[-1]["ent_coef"] < 1.0  # it has been trained down from SB3's initial 1.0
    row = diag.measure()  # of the final model (training went on after the last row)
    assert row["ent_coef"] == pytest.approx(math.exp(model.log_ent_coef.item()), rel=1e-6)
    assert row["episodes_truncated"] >= 8 and row["n_trunc"] > 0
    # a truncated 40-step episode pays ~0.05 a step: its continued MC value is near -50
    assert -56 < row["mc_trunc"] < -49
    # the callback's Q is the min of the twin critics on buffered (s, a)
    cols = buffer_columns(model.replay_buffer, 1000)
    x = th.as_tensor(cols[0]["obs"][:5])
    with th.no_grad():
        q = th.min(*model.critic(x, th.as_tensor(cols[0]["actions"][:5]))).numpy().ravel()
    np.testing.assert_allclose(_critic_q(model, cols[0]["obs"][:5], cols[0]["actions"][:5]), q)
    assert (tmp_path / "d.csv").read_text().count("\n") == 3
    assert 0.0 <= row["saturated"] <= 1.0 and row["obs10_max"] <= 1.0


def _tiny_entry(tmp_path, algo, **extra):
    import yaml

    entry = {"env_kwargs": {"obs_mode": "extended", "current_model": "none"}, "n_envs": 2,
             "policy": "MlpPolicy", "learning_starts": 10, "batch_size": 16,
             "policy_kwargs": {"net_arch": [16]}, **extra}  # fmt: skip
    path = tmp_path / f"{algo}.yml"
    path.write_text(yaml.safe_dump({"tiny": entry}))
    return path


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_critic_init_starts_every_head_and_its_target_there(tmp_path, algo):
    hp = load_hyperparams("tiny", _tiny_entry(tmp_path, algo, critic_init=-50), algo=algo)
    assert hp.critic_init == -50.0 and "critic_init" not in hp.algo_kwargs
    env = make_train_env(hp.env_kwargs, 2, 0)
    obs = th.as_tensor(np.stack([env.reset()[0]] * 64)) * th.linspace(0, 3, 64)[:, None]
    acts = th.linspace(-1, 1, 64)[:, None]
    model = make_model(hp, env, 0)
    with th.no_grad():
        for net in (model.critic, model.critic_target):
            q = th.cat(net(obs, acts), dim=1)
            assert q.shape == (64, 2)
            assert th.all((q > -52) & (q < -48)), q  # bias -50 plus a small random W h
    plain = make_model(load_hyperparams("tiny", _tiny_entry(tmp_path, algo), algo=algo), env, 0)
    with th.no_grad():
        assert th.cat(plain.critic(obs, acts), dim=1).abs().max() < 5  # SB3's init: Q ~ 0


@pytest.mark.parametrize("value", [True, "x", float("nan"), 1e7])
def test_critic_init_refuses_bad_values(tmp_path, value):
    with pytest.raises(ValueError, match="critic_init must be a number"):
        load_hyperparams("tiny", _tiny_entry(tmp_path, "sac", critic_init=value), algo="sac")


def test_critic_init_is_refused_for_ppo(tmp_path):
    path = _tiny_entry(tmp_path, "ppo", critic_init=-5)
    text = path.read_text()
    for key in ("learning_starts", "batch_size: 16"):
        text = "\n".join(line for line in text.splitlines() if key not in line)
    path.write_text(text + "\n")
    with pytest.raises(ValueError, match="critic_init is for off-policy algorithms"):
        load_hyperparams("tiny", path, algo="ppo")


def test_score_table_names_the_agent():
    """The suite score table (used by scripts/aggregate_score_files.py for SAC seeds) keys
    each seed's mission and leg rows under the given agent, beside the 0 / 1 references."""
    from baselines.imitation.experiment import AGENT, score_table

    res = {"missions": [{"name": "m0", "score": -8.0}], "legs": [{"name": "l0", "score": 0.5}]}
    table = score_table({3: {"currents": res}, 4: {"currents": res}}, agent="SAC-x")
    assert table.agents("currents-mission") == ["SAC-x", "HJB", "oracle"]
    assert table.scores[("currents-mission", "SAC-x", 3, "m0")] == -8.0
    assert table.scores[("currents-leg", "SAC-x", 4, "l0")] == 0.5
    assert "DAgger" == AGENT and AGENT in score_table({0: {"currents": res}}).agents("currents-leg")
