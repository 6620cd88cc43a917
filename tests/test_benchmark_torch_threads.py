"""``auv_gym.benchmark.evaluate`` and the full harness ``baselines.evaluation.evaluate`` run
a torch policy on ``torch_threads`` threads (default 1,
:data:`auv_gym.benchmark.policies.TORCH_THREADS`) and restore torch's setting after;
``None`` leaves it. Seen from inside the policy's ``predict``."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from auv_gym.benchmark import evaluate
from auv_gym.config import AUVConfig
from baselines.evaluation import FIG6_SETTINGS, Agent
from baselines.evaluation import evaluate as harness_evaluate

torch = pytest.importorskip("torch")


class ThreadSpy:
    """An SB3-style policy (``u = 0``) recording torch's thread count at every query."""

    def __init__(self) -> None:
        self.seen: set[int] = set()

    def predict(self, obs: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:  # fmt: skip
        self.seen.add(torch.get_num_threads())
        first = next(iter(obs.values())) if isinstance(obs, dict) else obs
        return np.zeros((first.shape[0], 1), dtype=np.float32), state


@pytest.fixture
def two_threads() -> Iterator[None]:
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    yield
    torch.set_num_threads(before)


@pytest.mark.parametrize(("given", "expected"), [({}, 1), ({"torch_threads": None}, 2),
                                                 ({"torch_threads": 3}, 3)])  # fmt: skip
def test_the_policy_runs_on_the_chosen_threads_and_torch_is_restored(
    two_threads: None, given: dict[str, Any], expected: int
) -> None:
    spy = ThreadSpy()
    evaluate(spy, tier="calm", episodes=1, **given)
    assert spy.seen == {expected}
    assert torch.get_num_threads() == 2


def test_an_informative_tier_runs_on_one_thread_too(two_threads: None) -> None:
    spy = ThreadSpy()
    evaluate(spy, tier="informative-short", episodes=1)
    assert spy.seen == {1}
    assert torch.get_num_threads() == 2


@pytest.mark.parametrize("bad", [0, -1, 1.5, "2"])
def test_a_bad_thread_count_is_refused_naming_the_field(bad: Any) -> None:
    with pytest.raises((ValueError, TypeError), match="torch_threads"):
        evaluate(ThreadSpy(), tier="calm", episodes=1, torch_threads=bad)


@pytest.mark.parametrize(("given", "expected"), [({}, 1), ({"torch_threads": None}, 2),
                                                 ({"torch_threads": 3}, 3)])  # fmt: skip
def test_the_full_harness_runs_the_policy_on_the_chosen_threads_too(
    two_threads: None, given: dict[str, Any], expected: int
) -> None:
    # before: baselines.evaluation.evaluate left torch on its default threads ({2} here)
    spy = ThreadSpy()
    hop = {"hop": np.array([[1.0, 1.0], [1.4, 1.3]])}
    harness_evaluate({"spy": Agent.fixed("spy", spy, "paper")}, hop, FIG6_SETTINGS[:2], 1, 0,
                     base_config=AUVConfig(max_time=1.0), progress=False, **given)  # fmt: skip
    assert spy.seen == {expected}
    assert torch.get_num_threads() == 2
    with pytest.raises((ValueError, TypeError), match="torch_threads"):
        harness_evaluate({"spy": Agent.fixed("spy", spy, "paper")}, hop, FIG6_SETTINGS[:1], 1, 0,
                         progress=False, torch_threads=0)  # fmt: skip
