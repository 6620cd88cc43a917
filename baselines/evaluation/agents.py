"""What is evaluated: agents (SB3-style predictors, built per setting) and settings.

An agent's predictor has SB3's ``predict``. A *privileged* predictor also has
``bind(env)``: the harness calls it with the native vector environment after the reset
that starts a batch's episodes and before the first ``predict``, so it can read the
episodes' missions, current fields and world state from the env (the observation stays
the env's). A predictor with ``set_active(mask)`` is told before every ``predict`` which
sub-environments (an ``(N,)`` bool mask) are still in the episode that counts; it need not
act for the others (their actions are ignored), so an oracle solves nothing for the
episodes that autoresets start.

The benchmark's agents (the :class:`Agent` constructors): the blind HJB feedback (``"HJB"``), the
heading law ``clip(3 phi)`` (``"heading-law"``), the current-compensating law
(``"compensating"``), the shipped PPO models and the world-frame HJB oracle (``"oracle"``).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.benchmark.rollout import Predictor
from auv_gym.benchmark.tiers import TIER_LABELS, check_tier, tier_overrides
from auv_gym.config import AUVConfig
from auv_gym.files import open_regular, read_text
from auv_gym.hjb import HJBConfig
from auv_gym.validation import require_extra
from baselines.classical import CurrentCompensatingAgent, HeadingLawAgent
from baselines.hjb_agent import HJBAgent

#: Name of the agent the paired differences are taken against by default (the blind HJB).
REFERENCE_AGENT = "HJB"
#: Name of the current-aware optimum (the oracle) in the normalised score, by default.
ORACLE_AGENT = "oracle"
#: Names of the classical guidance laws (:mod:`baselines.classical`).
HEADING_LAW_AGENT = "heading-law"
COMPENSATING_AGENT = "compensating"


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


#: Each benchmark tier's setting name (the report's), by tier (:data:`auv_gym.benchmark.TIERS`).
TIER_SETTING_NAMES = {"calm": "a_no_current", "currents": "b_gp_current",
                      "noisy": "c_gp_sigma025", "strong": "d_strong_currents"}  # fmt: skip


def tier_setting(tier: str) -> Setting:
    """The :class:`Setting` of a benchmark tier: its overrides and label are the tier's
    (:mod:`auv_gym.benchmark.tiers`), so the registered ids and the report agree."""
    tier = check_tier(tier)
    return Setting(TIER_SETTING_NAMES[tier], TIER_LABELS[tier], tier_overrides(tier))


#: The paper's three Fig. 6 cases (tiers ``calm``, ``currents``, ``noisy``). (c) keeps the
#: GP currents of (b) ("a more variable ocean current (sigma = 0.25)", Results) with the
#: HJB control computed for sigma = 0.25.
FIG6_SETTINGS: tuple[Setting, ...] = tuple(tier_setting(t) for t in ("calm", "currents", "noisy"))

#: The strong-current tier: GP currents of RMS speed 0.8 v (twice the default 0.4 v).
STRONG_CURRENTS = tier_setting("strong")

#: The benchmark's settings: the three Fig. 6 cases and the strong-current tier.
BENCHMARK_SETTINGS: tuple[Setting, ...] = (*FIG6_SETTINGS, STRONG_CURRENTS)


@dataclass(frozen=True)
class Agent:
    """A named agent: ``build(config)`` returns its predictor for one setting's config.

    ``obs_mode`` is the observation the predictor acts on (``"paper"``, ``"extended"``, or
    another of the env's modes); the environment is made with it and with ``obs_config``,
    further AUVConfig fields of the observation (e.g. a patch observation's size), applied
    on top of each setting's config.
    """

    name: str
    obs_mode: str
    build: Callable[[AUVConfig], Predictor]
    description: str = ""
    obs_config: dict[str, Any] = field(default_factory=dict)

    def env_config(self, config: AUVConfig) -> AUVConfig:
        """``config`` with this agent's observation (``obs_mode`` and ``obs_config``)."""
        return config.replace(**{**self.obs_config, "obs_mode": self.obs_mode})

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
            agent: Predictor = HJBAgent.from_config(HJBConfig.from_env_config(cfg, **grid))
            return agent

        return cls(name, "paper", build, "HJB feedback u(r, phi) solved for the setting's sigma")

    @classmethod
    def ppo(cls, name: str, path: str | Path) -> Agent:
        """A saved SB3 PPO model (``PPO.load`` alone; it acts on raw observations).

        Its observation is the one its training record (``<model>.json`` beside the zip)
        names: ``env_kwargs["obs_mode"]`` and the ``env_kwargs`` fields of the observation
        (:data:`OBS_FIELDS_PREFIXES`); without a record it is inferred from the model's
        observation space.
        """
        sb3 = require_extra("stable_baselines3", "learn", "a saved PPO model")
        with open_regular(path) as fh:
            model = sb3.PPO.load(fh, device="cpu")
        obs_mode, obs_config = _recorded_observation(Path(path))
        agent = cls.fixed(name, model, obs_mode)
        return cls(agent.name, agent.obs_mode, agent.build, f"PPO {Path(path).name}", obs_config)

    @classmethod
    def heading_law(cls, name: str = HEADING_LAW_AGENT, k: float = 3.0) -> Agent:
        """``u = clip(k phi)`` (:class:`baselines.classical.HeadingLawAgent`)."""
        law = HeadingLawAgent(k)
        return cls(name, "paper", lambda _cfg: law, f"heading law clip({k:g} phi)")

    @classmethod
    def compensating(cls, name: str = COMPENSATING_AGENT, k: float = 3.0) -> Agent:
        """The privileged current-compensating law
        (:class:`baselines.classical.CurrentCompensatingAgent`), a fresh one per batch."""
        return cls(
            name, "paper", lambda _cfg: CurrentCompensatingAgent(k),
            f"current-compensating law, gain {k:g} (privileged)",
        )  # fmt: skip

    @classmethod
    def oracle(cls, name: str = ORACLE_AGENT, **options: Any) -> Agent:
        """The world-frame HJB oracle (:class:`baselines.oracle.HJBOracleAgent`, privileged).

        ``options`` go to :class:`~baselines.oracle.HJBOracleAgent` (``h``, ``n_theta``,
        ``margin``, ``tol``, ``cache``, ``cache_dir``, ``progress``). One agent serves every
        setting: its solved legs are kept by (physics, leg, current placement).
        """
        from baselines.oracle import HJBOracleAgent  # needs numba (the oracle extra)

        agent = HJBOracleAgent(**options)
        return cls(name, "paper", lambda _cfg: agent, f"world-frame HJB oracle {agent!r}")


#: ``env_kwargs`` keys of a training record that describe the observation (beside
#: ``obs_mode``): fields whose names start with one of these.
OBS_FIELDS_PREFIXES = ("obs_", "patch")


def _recorded_observation(path: Path) -> tuple[str | None, dict[str, Any]]:
    """``(obs_mode, other observation fields)`` from a model's training record, if any."""
    record = path.with_suffix(".json")
    if not record.exists():  # a folder or FIFO there is refused by read_text, not ignored
        return None, {}
    try:
        kwargs = json.loads(read_text(record)).get("env_kwargs") or {}
    except (ValueError, AttributeError) as exc:
        raise ValueError(f"{record}: not a readable training record ({exc})") from exc
    mode = kwargs.get("obs_mode")
    extra = {k: v for k, v in kwargs.items()
             if k != "obs_mode" and k.startswith(OBS_FIELDS_PREFIXES)}  # fmt: skip
    return (str(mode) if mode is not None else None), extra


def as_agent(name: str, agent: Any) -> Agent:
    """``agent`` named ``name`` (the key it is evaluated under) if it is an :class:`Agent`,
    else :meth:`Agent.fixed` of it."""
    if not isinstance(agent, Agent):
        return Agent.fixed(name, agent)
    return agent if agent.name == name else replace(agent, name=name)
