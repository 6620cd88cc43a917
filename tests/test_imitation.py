"""DAgger from the oracle (baselines/imitation): labels, seeds, determinism, loss power."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("numba")
torch = pytest.importorskip("torch")

from auv_gym.envs.waypoint import AUVWaypointEnv  # noqa: E402
from baselines.imitation.dagger import (  # noqa: E402
    DaggerConfig,
    Labelled,
    Learner,
    collect,
    run_dagger,
)
from baselines.oracle import HJBOracleAgent  # noqa: E402
from baselines.training.pool import (  # noqa: E402
    TierPool,
    check_disjoint,
    check_seeds,
    derived_seeds,
    draw_pool,
    suite_placements,
    suite_seeds,
)


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """Small MLPs are fastest on one thread (and the machine is shared)."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


class LawExpert:
    """A cheap expert for the loop's plumbing: ``u = clip(k (phi + offset))``."""

    def __init__(self, k: float = 3.0, offset: float = 0.0) -> None:
        self.k, self.offset = k, offset

    def bind(self, env: object) -> LawExpert:
        return self

    def set_active(self, mask: object) -> None:
        pass

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return np.clip(self.k * (np.asarray(obs)[:, 1] + self.offset), -1.0, 1.0)

    def predict(self, obs: np.ndarray, state: object = None, **_: object) -> tuple:
        return self(obs).reshape(-1, 1).astype(np.float32), state


def _tiny(**kw: object) -> DaggerConfig:
    base = dict(tiers=("currents",), pool_sizes=(2,), episodes=2, rounds=2, waypoints=2,
                max_steps=120, stride=1, grad_steps=40, batch_size=64, oracle_h=0.1)  # fmt: skip
    base.update(kw)
    return DaggerConfig(**base)  # type: ignore[arg-type]


def test_default_pools_and_collection_seeds_are_disjoint_from_the_suite() -> None:
    cfg = DaggerConfig()
    taken, places = suite_seeds(), suite_placements()
    assert len(taken) == 6 * 32 + 8 * 32 and len(places) > 10  # the suite: 14 items x 32
    for tier, n in zip(cfg.tiers, cfg.pool_sizes, strict=True):
        pool = draw_pool(cfg.env_config(tier), tier, n)
        check_disjoint(pool)
        assert not set(pool.draw_seeds) & taken
        assert not {p for p in pool.placements if p is not None} & places
        for seed in range(5):
            for r in range(cfg.rounds + 1):
                assert not set(derived_seeds(n * cfg.episodes, seed, r, tier)) & taken
    # power: a suite seed, placement or mission is refused
    one = next(iter(taken))
    with pytest.raises(ValueError, match="suite's episode seeds"):
        check_seeds([1, one], "collection")
    pool = draw_pool(cfg.env_config("currents"), "currents", 2)
    clash = dataclasses.replace(pool, placements=(next(iter(places)), pool.placements[1]))
    with pytest.raises(ValueError, match="placements"):
        check_disjoint(clash)
    from auv_gym.benchmark.suite import load_suite

    leg = load_suite().legs["currents"][0]
    with pytest.raises(ValueError, match="mission is the suite's"):
        check_disjoint(TierPool("currents", (leg.waypoints,), (None,), (1,)))


def test_labels_are_the_oracles_action_on_the_states_the_learner_visits() -> None:
    """Replay each labelled flight in a fresh single env with its seed, mission and placement
    and the recorded actions; a fresh oracle (no cache) queried there gives the labels."""
    cfg = _tiny()
    conf = cfg.env_config("currents")
    pool = draw_pool(conf, "currents", 1)
    weak = LawExpert(offset=0.3)
    seeds = derived_seeds(2, 99, 1, "currents")
    got = collect(HJBOracleAgent(h=0.1, cache=False), conf, pool, seeds, learner=weak,
                  episodes=2, max_steps=60, stride=1)  # fmt: skip
    d = got.data
    assert np.array_equal(d.action, weak(d.obs))  # the learner flew these states
    assert np.mean(np.abs(d.action - d.label)) > 0.05  # and it is not the expert
    for i in range(2):
        rows = np.flatnonzero(d.state[:, 4] == i)
        env = AUVWaypointEnv(config=conf)
        obs, _ = env.reset(
            seed=seeds[i],
            options={"mission": pool.missions[0], "current_placement": pool.placements[0]},
        )
        oracle = HJBOracleAgent(h=0.1, cache=False).bind(env)
        labels, shifted = [], []
        for j in rows:
            assert np.allclose(obs, d.obs[j], atol=1e-6)
            labels.append(float(oracle.predict(obs)[0][0]))
            obs, *_ = env.step(np.array([d.action[j]], dtype=np.float32))
            shifted.append(float(oracle.predict(obs)[0][0]))
        assert np.allclose(labels, d.label[rows], atol=1e-6)
        # power: the label one step late (the next state's action) does not match
        assert not np.allclose(shifted, d.label[rows], atol=1e-3)


def test_dagger_is_deterministic_for_a_seed() -> None:
    cfg = _tiny()
    pools = {"currents": draw_pool(cfg.env_config("currents"), "currents", 2)}

    def run(seed: int) -> tuple[list, list]:
        res = run_dagger(cfg, seed, expert=LawExpert(), pools=pools)
        w = [p.detach().numpy().copy() for p in res.learner.params]
        hist = [{k: v for k, v in r.items() if k != "wall_time_s"} for r in res.history]
        return w, hist

    a, b, c = run(3), run(3), run(4)
    assert all(np.array_equal(x, y) for x, y in zip(a[0], b[0], strict=True))
    assert a[1] == b[1]
    assert not all(np.array_equal(x, y) for x, y in zip(a[0], c[0], strict=True))
    assert [r["driver"] for r in a[1]] == ["expert", "learner", "learner"]


def test_the_fit_detects_a_permutation_of_the_labels() -> None:
    """Cloned from the right labels the held-out error is small; from permuted labels
    (the same values, paired with the wrong states) it is not."""
    cfg = _tiny(pool_sizes=(4,), max_steps=200)
    conf = cfg.env_config("currents")
    pool = draw_pool(conf, "currents", 4)
    got = collect(LawExpert(), conf, pool, derived_seeds(8, 7, 0, "currents"), learner=None,
                  episodes=2, max_steps=200, stride=1)  # fmt: skip
    d, rng = got.data, np.random.default_rng(0)
    held = rng.random(len(d)) < 0.2
    train = Labelled(*(getattr(d, k)[~held] for k in ("obs", "label", "action", "state")))
    perm = dataclasses.replace(train, label=rng.permutation(train.label))

    def heldout(data: Labelled) -> float:
        lr = Learner(conf, (64, 64), 0)
        lr.fit(data, 400, 128, 1e-3, np.random.default_rng(1))
        return float(np.mean((lr.act(d.obs[held]) - d.label[held]) ** 2))

    right, wrong = heldout(train), heldout(perm)
    assert right < 0.25 * wrong, (right, wrong)


def test_a_saved_learner_is_a_ppo_zip_the_suite_loads_with_its_observation(tmp_path) -> None:
    from baselines.aggregate.multiseed import model_agent
    from baselines.imitation.experiment import load_policy, save_policy

    cfg = _tiny(obs={"patch_size": 3, "patch_spacing": 0.2})
    conf = cfg.env_config("currents")
    learner = Learner(conf, (16, 16), 0)
    record = {"algo": "ppo", "env_kwargs": {"obs_mode": "patch", **dict(cfg.obs)}}
    path = save_policy(tmp_path / "dagger-s0.zip", learner, record, force=False)
    obs = np.random.default_rng(0).normal(size=(7, 11 + 2 * 9)).astype(np.float32)
    policy, mode, fields = load_policy(path)
    assert (mode, fields) == ("patch", {"patch_size": 3, "patch_spacing": 0.2})
    assert np.allclose(policy.predict(obs, deterministic=True)[0].ravel(), learner.act(obs))
    agent = model_agent("DAgger-s0", path)  # the path of auv-gym score and multiseed
    assert agent.obs_mode == "patch" and agent.obs_config == fields
    with pytest.raises(FileExistsError, match="exists"):
        save_policy(path, learner, record, force=False)


def test_the_score_table_gives_rliables_iqm_over_seeds_and_missions() -> None:
    from scipy.stats import trim_mean

    from baselines.aggregate import aggregate
    from baselines.imitation.experiment import score_table

    rng = np.random.default_rng(5)
    x = rng.normal(0.7, 0.3, size=(3, 6))
    legs = rng.normal(0.4, 0.5, size=(3, 8))

    def res(i: int) -> dict:
        return {"missions": [{"name": f"m{j}", "score": x[i, j]} for j in range(6)],
                "legs": [{"name": f"l{j}", "score": legs[i, j]} for j in range(8)]}  # fmt: skip

    table = score_table({s: {"strong": res(s)} for s in range(3)})
    agg = aggregate(table, 0, reps=200, profile_reps=50)
    iqm = {(s.setting, e.agent): e.estimate for s in agg.settings for e in s.estimates
           if e.metric == "iqm"}  # fmt: skip
    assert np.isclose(iqm[("strong-mission", "DAgger")], trim_mean(x.ravel(), 0.25))
    assert np.isclose(iqm[("strong-leg", "DAgger")], trim_mean(legs.ravel(), 0.25))
    assert iqm[("strong-leg", "HJB")] == 0.0 and iqm[("strong-leg", "oracle")] == 1.0


def test_the_dagger_flags_reach_the_config_and_its_labeller(tmp_path) -> None:
    """``--train-tiers``, ``--pools`` and ``--oracle-h`` set the run's training tiers, pools
    and the labelling oracle's grid step (the expert the run builds from the config)."""
    from baselines.cli import build_parser
    from baselines.cli.experiments import dagger_config
    from baselines.imitation.dagger import make_expert

    parse = build_parser().parse_args
    cfg = dagger_config(parse(["dagger", str(tmp_path), "--train-tiers", "d", "--pools", "8",
                               "--oracle-h", "0.025", "--rounds", "7"]))  # fmt: skip
    assert (cfg.tiers, cfg.pool_sizes, cfg.rounds) == (("strong",), (8,), 7)
    assert cfg.oracle_h == 0.025 and make_expert(cfg).resolution["h"] == 0.025
    assert cfg.env_config("strong") == DaggerConfig(tiers=("strong",), pool_sizes=(8,)).env_config(
        "strong"
    )
    default = dagger_config(parse(["dagger", str(tmp_path)]))
    assert default == DaggerConfig() and make_expert(default).resolution["h"] == 0.05


@pytest.mark.parametrize(
    ("flags", "names"),
    [
        (["--oracle-h", "0.2"], "oracle_h"),  # above delta: the world solver would refuse
        (["--oracle-h", "0"], "--oracle-h"),
        (["--train-tiers", "strong", "--pools", "6,20,20"], "--pools"),
        (["--train-tiers", "windy", "--pools", "4"], "--train-tiers"),
        (["--train-tiers", "strong,d", "--pools", "4,4"], "--train-tiers"),
    ],
)
def test_bad_dagger_flags_exit_2_with_one_line_naming_them(tmp_path, capsys, flags,
                                                           names) -> None:  # fmt: skip
    from baselines.cli import exit_status

    out = tmp_path / "run"
    assert exit_status(["dagger", str(out), "--seeds", "0", *flags]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and names in err
    assert not out.exists()  # refused before anything was trained or written


def test_the_labellers_per_item_scores_pair_each_item_with_its_references(monkeypatch) -> None:
    """The blind law flown as the "labeller" replays the suite's blind references, so its
    score is exactly 0 on every mission and leg, and on the track (the suite's rule)."""
    from baselines import suite as suite_refs
    from baselines.imitation import experiment

    monkeypatch.setattr(experiment, "make_expert", lambda *a, **k: suite_refs.blind_agent("strong"))
    got = experiment.expert_scores(DaggerConfig(), tiers=("strong",), episodes=1)["strong"]
    for track, n in (("mission", 6), ("leg", 8)):
        items = got[track]["items"]
        assert len(items) == n and all(v == 0.0 for v in items.values())
        assert got[track]["score"] == 0.0
