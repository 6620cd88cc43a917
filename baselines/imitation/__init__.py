"""Imitation of the oracle (issue 20, item 1): DAgger from
:class:`baselines.oracle.HJBOracleAgent` into an SB3 PPO MLP on the ``patch`` observation.

:mod:`~baselines.training.pool` (fresh training missions, placements and seeds, checked
disjoint from the suite's) -> :mod:`~baselines.imitation.dagger` (the labelled
collections, the learner's fit, the DAgger loop) -> :mod:`~baselines.imitation.experiment`
(seeds saved as PPO zips with their records, scored on the suite, aggregated with
rliable; ``auv-gym dagger``).
"""
