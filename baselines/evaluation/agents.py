"""What is evaluated: agents (SB3-style predictors, built per setting) and settings.

An agent's predictor has SB3's ``predict``. A *privileged* predictor also has
``bind(env)``: the harness calls it with the native vector environment after the reset
that starts a batch's episodes and before the first ``predict``, so it can read the
episodes' missions, current fields and world state from the env (the observation stays
the env's).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from auv_gym.config import AUVConfig

#: Name of the agent the paired differences are taken against by default (the blind HJB).
REFERENCE_AGENT = "HJB"
#: Name of the current-aware optimum (the oracle) in the normalised score, by default.
ORACLE_AGENT = "oracle"


class Predictor(Protocol):
    """SB3's ``predict`` protocol (``stable_baselines3.PPO`` and ``HJBAgent`` both have it)."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]: ...


@dataclass(frozen=True)
class Setting:
    """An evaluation condition: AUVConfig overrides applied to the base config.

    An agent built per setting (the HJB agent) is solved for the setting's own physics, so
    in Fig. 6c (``sigma`` = 0.25) the HJB feedback is the one computed for ``sigma`` = 0.25.
    """

    name: str
    label: str
    overrides: dict[str, Any] = field(default_factory=dict)

    def config(self, base: AUVConfig) -> AUVConfig:
        return base.replace(**self.overrides)


#: The paper's three Fig. 6 cases. (c) keeps the GP currents of (b) ("a more variable
#: ocean current (sigma = 0.25)", Results) with the HJB control computed for sigma = 0.25.
FIG6_SETTINGS: tuple[Setting, ...] = (
    Setting("a_no_current", "(a) no currents, σ = 0.05", {"current_model": "none", "sigma": 0.05}),
    Setting(
        "b_gp_current", "(b) GP currents, σ = 0.05", {"current_model": "gradient", "sigma": 0.05}
    ),
    Setting(
        "c_gp_sigma025", "(c) GP currents, σ = 0.25", {"current_model": "gradient", "sigma": 0.25}
    ),
)

#: The strong-current tier: GP currents of RMS speed 0.8 v (twice the default 0.4 v).
STRONG_CURRENTS = Setting(
    "d_strong_currents",
    "(d) strong GP currents (RMS 0.8 v), σ = 0.05",
    {"current_model": "gradient", "sigma": 0.05, "current_strength": 0.8,
     "current_strength_units": "vehicle_speed"},
)  # fmt: skip

#: The benchmark's settings: the three Fig. 6 cases and the strong-current tier.
BENCHMARK_SETTINGS: tuple[Setting, ...] = (*FIG6_SETTINGS, STRONG_CURRENTS)


@dataclass(frozen=True)
class Agent:
    """A named agent: ``build(config)`` returns its predictor for one setting's config.

    ``obs_mode`` is the observation the predictor acts on (``"paper"`` or ``"extended"``);
    the environment is made with it.
    """

    name: str
    obs_mode: str
    build: Callable[[AUVConfig], Predictor]
    description: str = ""

    @classmethod
    def fixed(cls, name: str, predictor: Any, obs_mode: str | None = None) -> Agent:
        """The same predictor in every setting; ``obs_mode`` from its observation space."""
        if obs_mode is None:
            space = getattr(predictor, "observation_space", None)
            dim = None if space is None else int(np.prod(space.shape))
            obs_mode = {2: "paper", 11: "extended"}.get(dim or 0, "")
            if not obs_mode:
                raise ValueError(
                    f"obs_mode of agent {name!r} must be given (cannot infer it from {space})"
                )
        return cls(name, obs_mode, lambda _cfg: predictor)

    @classmethod
    def hjb(cls, name: str = REFERENCE_AGENT, **grid: Any) -> Agent:
        """The HJB feedback, solved (or loaded from the cache) for each setting's physics."""

        def build(cfg: AUVConfig) -> Predictor:
            from auv_gym.hjb import HJBConfig
            from baselines.hjb_agent import HJBAgent

            agent: Predictor = HJBAgent.from_config(HJBConfig.from_env_config(cfg, **grid))
            return agent

        return cls(name, "paper", build, "HJB feedback u(r, phi) solved for the setting's sigma")

    @classmethod
    def ppo(cls, name: str, path: str | Path) -> Agent:
        """A saved SB3 PPO model (``PPO.load`` alone; it acts on raw observations)."""
        from stable_baselines3 import PPO

        model = PPO.load(str(path), device="cpu")
        agent = cls.fixed(name, model)
        return cls(agent.name, agent.obs_mode, agent.build, f"PPO {Path(path).name}")


def as_agent(name: str, agent: Any) -> Agent:
    """``agent`` itself if it is an :class:`Agent`, else :meth:`Agent.fixed` of it."""
    return agent if isinstance(agent, Agent) else Agent.fixed(name, agent)
