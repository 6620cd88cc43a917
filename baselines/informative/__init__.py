"""Baselines for ``AUVInformative-v0`` (docs/MODEL.md §6): the paper's decoupled method
(its waypoint plan tracked by the HJB feedback), a budget-aware planner tracked by the
same feedback, and a greedy receding-horizon law; rollouts on common noise.

Modules: :mod:`.paths` (the env's rule along a polyline, land checks, ``E[T]`` per leg) →
:mod:`.planner` (paper and budget-aware plans) → :mod:`.agents` → :mod:`.evaluate`.
"""
