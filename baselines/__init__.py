"""Agents for ``AUVWaypoint-v0``: the paper's HJB feedback and stable-baselines3 policies.

Every agent has stable-baselines3's ``predict(observation, state=None, episode_start=None,
deterministic=...) -> (action, state)``, so one evaluation harness serves all of them.
"""
