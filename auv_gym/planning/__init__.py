"""Maximally-informative waypoints: ``R_tot``, constraints and simulated annealing.

Anderson et al. (ASME DSCC 2012), eq. 1–2 and 6–8 and Appendix A / Algorithm 1
(docs/MODEL.md §1). A path ``P = (p_1, ..., p_N)``, ``p_i = (lon, lat)`` in degrees, gathers
``R_tot(P) = R(p_1) + sum_{i=2..N} R(p_i) prod_{k<i} phi(p_i, p_k)``, with ``phi = 0``
within ``D_R`` of an earlier point, subject to ``|p_{i+1} - p_i| < V_R``, ``p_1 = p_start``,
``p_N = p_end``. :func:`plan_waypoints` maximises ``R_tot`` and returns a :class:`Mission`.
Methods:

- ``"paper"`` -- Algorithm 1 read literally: energy ``E = -R_tot``, ``tau_0 = 100``,
  ``tau <- 0.99 tau`` when ``n_attempts >= 2000`` or ``n_success >= 20`` (both counters then
  reset to 1, so a level holds at most 1999 attempts or 19 acceptances), stop when
  ``tau < 1e-8``; a move adds ``N(0, 0.01^2 I)`` to one interior point, re-drawn until the
  constraints hold (re-draws are not attempts); accept when ``exp((E - E')/tau) > U[0, 1)``.
  The initial guess is ``n`` points evenly spaced on the segment start–end (points of it
  on land with ``allow_land=False``, or outside the grid with ``within_bounds=True``, are
  moved to the nearest admissible grid node, :func:`repair_initial_guess`). The chain's
  *final* state is returned, as in Algorithm 1; the best state it visited is reported
  beside it in ``Mission.info["best_seen_reduction"]`` / ``["best_seen_waypoints"]``.
- ``"adaptive"`` -- the stronger option (beyond the paper): ``chains`` independent chains
  (default 8) started from the greedy path and from randomised (GRASP-style) greedy paths,
  each cooled like the paper but 3x faster by default (:meth:`AnnealingSchedule.adaptive`)
  with the step standard deviation adapted per level towards
  :data:`ADAPTIVE_TARGET_ACCEPTANCE` (between ``step_std / 100`` and ``V_R / 2``), so the
  hot phase crosses the map instead of diffusing by 0.01° steps and the cold phase refines;
  a chain stops once frozen (:data:`ADAPTIVE_FREEZE_LEVELS` levels below
  :data:`ADAPTIVE_FREEZE_RATE` acceptance). Each chain keeps the best state it visited
  (its initial state counts, so the result is never below the greedy path chain 0 starts
  from) and the best of those is returned (``info["chain_values"]``;
  ``info["chain_final_values"]`` holds the final states).
- ``"greedy"`` -- baseline: each interior point in turn is the grid node of largest
  marginal gain reachable from the previous one from which the end stays reachable.
- ``"random"`` -- baseline: the best of ``restarts`` random feasible missions
  (:func:`random_feasible_mission`; off land when ``allow_land=False``).

Constraints beyond the paper, both documented flags of :func:`plan_waypoints`:
``within_bounds=True`` keeps interior points inside the field's lon/lat box (``R`` is not
known outside); ``allow_land=True`` lets interior points lie over land (the paper does not
forbid it; ``R = 0`` on land in the shipped field, so they gain nothing there), and
``allow_land=False`` keeps them off land nodes in every method.

Modules: :mod:`.objective` (eq. 1–8), :mod:`.mission` (Mission, schedule, history, JSON),
:mod:`.constructive` (straight, repaired, random and greedy paths), :mod:`.chain` (moves,
levels), :mod:`.anneal` (the incremental chain), :mod:`.reference` (the full
re-evaluation oracle), :mod:`.planner` (:func:`plan_waypoints`).
"""

from auv_gym.planning.chain import (
    ADAPTIVE_FREEZE_LEVELS,
    ADAPTIVE_FREEZE_RATE,
    ADAPTIVE_STEP_FLOOR,
    ADAPTIVE_TARGET_ACCEPTANCE,
    MAX_REDRAWS,
)
from auv_gym.planning.constructive import (
    default_endpoints,
    greedy_waypoints,
    random_feasible_mission,
    repair_initial_guess,
    straight_initial_guess,
)
from auv_gym.planning.mission import AnnealingHistory, AnnealingSchedule, Mission
from auv_gym.planning.objective import (
    PAPER_D_R,
    PAPER_N,
    PAPER_V_R,
    FieldLike,
    FloatArray,
    alive,
    constraint_violations,
    is_feasible,
    step_lengths,
    total_reduction,
)
from auv_gym.planning.planner import (
    ADAPTIVE_CHAINS,
    ADAPTIVE_GREEDY_ALPHA,
    METHODS,
    RANDOM_RESTARTS,
    Method,
    plan_waypoints,
)

__all__ = [
    "ADAPTIVE_CHAINS",
    "ADAPTIVE_FREEZE_LEVELS",
    "ADAPTIVE_FREEZE_RATE",
    "ADAPTIVE_GREEDY_ALPHA",
    "ADAPTIVE_STEP_FLOOR",
    "ADAPTIVE_TARGET_ACCEPTANCE",
    "MAX_REDRAWS",
    "METHODS",
    "PAPER_D_R",
    "PAPER_N",
    "PAPER_V_R",
    "RANDOM_RESTARTS",
    "AnnealingHistory",
    "AnnealingSchedule",
    "FieldLike",
    "FloatArray",
    "Method",
    "Mission",
    "alive",
    "constraint_violations",
    "default_endpoints",
    "greedy_waypoints",
    "is_feasible",
    "plan_waypoints",
    "random_feasible_mission",
    "repair_initial_guess",
    "step_lengths",
    "straight_initial_guess",
    "total_reduction",
]
