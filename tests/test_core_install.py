"""The core install (gymnasium, numpy, scipy) runs the env, the HJB feedback, the planner
and the benchmark suite (a plain callable scored by ``auv_gym.benchmark.evaluate``); the
optional dependencies are named by their install extra.

Each check runs in a fresh interpreter whose import system refuses the optional packages
(a ``sys.meta_path`` finder raising ``ImportError`` for them, as if they were not
installed), so an import of torch, stable-baselines3, numba, matplotlib, tqdm, rich or
pyyaml anywhere on these paths fails the test.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: The packages of the extras (learn: torch, SB3, tqdm, rich, pyyaml; oracle: numba;
#: plot: matplotlib), refused by the blocker.
BLOCKED = ("torch", "stable_baselines3", "numba", "matplotlib", "tqdm", "rich", "yaml")

BLOCKER = f"""
import importlib.abc, sys
BLOCKED = {BLOCKED!r}
class _Blocker(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ImportError(f"No module named {{name!r}} (blocked by the test)", name=name)
        return None
for _name in list(sys.modules):
    if _name.split(".")[0] in BLOCKED:
        raise SystemExit(f"{{_name}} was imported before the blocker")
sys.meta_path.insert(0, _Blocker())
"""


def run_blocked(body: str, tmp_path: Path) -> dict[str, object]:
    """Run ``body`` after the blocker in a subprocess; it prints one JSON line, returned."""
    script = BLOCKER + textwrap.dedent(body)
    env = {**os.environ, "PYTHONPATH": str(ROOT), "AUV_GYM_CACHE": str(tmp_path / "cache")}
    proc = subprocess.run(
        [sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True,
        text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    out: dict[str, object] = json.loads(proc.stdout.strip().splitlines()[-1])
    return out


def test_blocker_refuses_the_optional_packages(tmp_path: Path) -> None:
    """The test's own power: with the blocker, importing any of them fails."""
    out = run_blocked(
        f"""
        import json, importlib
        failed = []
        for name in {BLOCKED!r}:
            try:
                importlib.import_module(name)
            except ImportError:
                failed.append(name)
        print(json.dumps({{"failed": failed}}))
        """,
        tmp_path,
    )
    assert out["failed"] == list(BLOCKED)


def test_env_hjb_agent_and_planner_run_without_the_extras(tmp_path: Path) -> None:
    out = run_blocked(
        """
        import json, sys
        import numpy as np
        import gymnasium as gym
        import auv_gym
        from auv_gym.planning import AnnealingSchedule
        from baselines.hjb_agent import HJBAgent

        env = gym.make("AUVWaypoint-v0", current_model="gradient")
        obs, _ = env.reset(seed=0)
        agent = HJBAgent.from_config(env.unwrapped.config)  # solves: the cache is empty
        done, steps = False, 0
        while not done:
            action, _ = agent.predict(obs)
            obs, _, terminated, truncated, info = env.step(action)
            done, steps = terminated or truncated, steps + 1
        venv = gym.make_vec("AUVWaypoint-v0", num_envs=8, vectorization_mode="vector_entry_point")
        vobs, _ = venv.reset(seed=1)
        for _ in range(50):
            vobs, *_ = venv.step(agent.predict(vobs)[0])
        quick = AnnealingSchedule(t0=1.0, cooling=0.5, t_min=1e-2, max_attempts=50)
        mission = auv_gym.plan_waypoints(auv_gym.UncertaintyField.default(), n=6, seed=0,
                                         schedule=quick)
        mission_env = gym.make("AUVWaypoint-v0")
        mission_env.reset(seed=2, options={"mission": mission})
        import baselines
        shipped = baselines.SHIPPED_MODELS["ppo_patch"].obs_mode  # the table needs no SB3
        loaded = sorted({m.split(".")[0] for m in sys.modules} & set(BLOCKED))
        print(json.dumps({"reason": info["reason"], "steps": steps, "vobs": list(vobs.shape),
                          "waypoints": len(mission.waypoints), "loaded": loaded,
                          "shipped": shipped}))
        """,
        tmp_path,
    )
    assert out["reason"] == "reached" and int(out["steps"]) > 10  # type: ignore[call-overload]
    assert out["vobs"] == [8, 2] and out["waypoints"] == 6
    assert out["loaded"] == [] and out["shipped"] == "patch"


def test_a_callable_is_scored_on_the_suite_without_the_extras(tmp_path: Path) -> None:
    out = run_blocked(
        """
        import json, sys
        import numpy as np
        from auv_gym import benchmark

        result = benchmark.evaluate(lambda obs: np.clip(3.0 * obs[:, 1], -1, 1), tier="calm",
                                    episodes=2)
        loaded = sorted({m.split(".")[0] for m in sys.modules} & set(BLOCKED))
        print(json.dumps({"score": result.score, "reached": result.reached_rate,
                          "loaded": loaded, "tiers": list(benchmark.TIERS)}))
        """,
        tmp_path,
    )
    assert out["loaded"] == [] and out["tiers"] == ["calm", "currents", "noisy", "strong"]
    assert isinstance(out["score"], float) and out["reached"] == 1.0


#: Optional features and the extra their error must name.
OPTIONAL = {
    "render": (
        "import gymnasium as gym, auv_gym\n"
        "e = gym.make('AUVWaypoint-v0', render_mode='rgb_array'); e.reset(seed=0); e.render()",
        "plot",
    ),
    "oracle solver": ("from auv_gym.hjb import solve_leg", "oracle"),
    "planner progress bar": (
        "import auv_gym\nfrom auv_gym.planning import AnnealingSchedule\n"
        "auv_gym.plan_waypoints(auv_gym.UncertaintyField.default(), n=5, seed=0, progress=True,"
        " schedule=AnnealingSchedule(t0=1.0, cooling=0.5, t_min=0.1, max_attempts=5))",
        "learn",
    ),
    "SB3 adapter": ("from baselines.sb3_vec import NativeVecEnv", "learn"),
    "training": ("from baselines.training import train", "learn"),
    "shipped model": ("import baselines\nbaselines.load_shipped('ppo_paper')", "learn"),
    "evaluation figures": (
        "from baselines.evaluation.figures import _pyplot\n_pyplot()",
        "plot",
    ),
}


@pytest.mark.parametrize("feature", sorted(OPTIONAL))
def test_a_missing_extra_is_named_in_the_error(feature: str, tmp_path: Path) -> None:
    code, extra = OPTIONAL[feature]
    out = run_blocked(
        f"""
        import json
        try:
            exec({code!r})
            message = None
        except ImportError as exc:
            message = str(exc)
        print(json.dumps({{"message": message}}))
        """,
        tmp_path,
    )
    message = out["message"]
    assert isinstance(message, str), f"{feature}: no ImportError without the {extra} extra"
    assert f'pip install "auv_gym[{extra}]"' in message, message


def test_the_evaluation_suite_and_cli_import_without_the_extras(tmp_path: Path) -> None:
    """``import baselines.evaluation`` once pulled numba in (the oracle's solver, imported at
    module level by the agents); the oracle extra is needed only to build the oracle."""
    out = run_blocked(
        """
        import json
        import baselines.cli, baselines.evaluation, baselines.leaderboard, baselines.suite
        from baselines.evaluation import Agent
        Agent.heading_law()
        try:
            Agent.oracle()
            message = None
        except ImportError as exc:
            message = str(exc)
        print(json.dumps({"message": message}))
        """,
        tmp_path,
    )
    assert 'pip install "auv_gym[oracle]"' in str(out["message"]), out
