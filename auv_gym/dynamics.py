"""Vehicle kinematics and relative coordinates (MODEL.md §2), as pure batched functions.

Every environment, solver, agent and script calls these; nothing re-derives them.

The functions use only arithmetic and the five functions of a *backend* namespace
(``cos, sin, sqrt, hypot, arctan2``), so the same source runs on NumPy arrays of any shape
(``xp=NUMPY``, the default) and on Python floats (``xp=SCALAR``, which the single
environment uses because NumPy's per-call overhead dominates a batch of one).
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any, TypeVar

import numpy as np

T = TypeVar("T", float, np.ndarray)

NUMPY = SimpleNamespace(cos=np.cos, sin=np.sin, sqrt=np.sqrt, hypot=np.hypot, arctan2=np.arctan2)
"""Backend for NumPy arrays (any shape, broadcasting)."""

SCALAR = SimpleNamespace(
    cos=math.cos, sin=math.sin, sqrt=math.sqrt, hypot=math.hypot, arctan2=math.atan2
)
"""Backend for Python floats."""

TWO_PI = 2.0 * math.pi


def wrap_angle(angle: T) -> T:
    """Wrap an angle (array or float) to ``[-pi, pi)``."""
    return (angle + math.pi) % TWO_PI - math.pi


def euler_maruyama_step(
    x: T,
    y: T,
    theta: T,
    u: T,
    current_x: T | float,
    current_y: T | float,
    noise_x: T,
    noise_y: T,
    *,
    v: float,
    sigma: float,
    rho_min: float,
    dt: float,
    xp: Any = NUMPY,
) -> tuple[T, T, T]:
    """One Euler–Maruyama step of eq. 3–5 with a current (MODEL.md §3).

        x' = x + (v cos(theta) + c_x) dt + sigma sqrt(dt) n_x
        y' = y + (v sin(theta) + c_y) dt + sigma sqrt(dt) n_y
        theta' = theta + (u / rho_min) dt            (exact: u is held over the step)

    ``noise_x``, ``noise_y`` are standard normal draws; ``u`` is assumed in [-1, 1]; the
    current is evaluated at the start of the step (Itô). Heading is not wrapped.
    """
    s = sigma * math.sqrt(dt)
    x_new = x + (v * xp.cos(theta) + current_x) * dt + s * noise_x
    y_new = y + (v * xp.sin(theta) + current_y) * dt + s * noise_y
    theta_new = theta + (u / rho_min) * dt
    return x_new, y_new, theta_new


def relative_coordinates(
    x: T, y: T, theta: T, target_x: T | float, target_y: T | float, *, xp: Any = NUMPY
) -> tuple[T, T]:
    """Distance ``r`` and viewing angle ``phi`` to the target (eq. 10–11).

    ``r = |p_target - p|`` and ``phi = atan2(dy, dx) - theta`` wrapped to ``[-pi, pi)``:
    positive ``phi`` means the target lies to the left of the heading.
    """
    dx = target_x - x
    dy = target_y - y
    r = xp.hypot(dx, dy)
    phi = wrap_angle(xp.arctan2(dy, dx) - theta)
    return r, phi


def relative_drift(
    r: T, phi: T, u: T | float, *, v: float, sigma: float, rho_min: float, xp: Any = NUMPY
) -> tuple[T, T]:
    """Drift ``b = (b_r, b_phi)`` of the relative coordinates (eq. 14–15, 17).

    b_r   = -v cos(phi) + sigma^2 / (2 r)        (the Itô term is real)
    b_phi = (v / r) sin(phi) - u / rho_min
    """
    b_r = -v * xp.cos(phi) + sigma * sigma / (2.0 * r)
    b_phi = (v / r) * xp.sin(phi) - u / rho_min
    return b_r, b_phi


def relative_diffusion(r: T, *, sigma: float) -> tuple[T, T]:
    """Diagonal diffusion ``a = diag(sigma^2, sigma^2 / r^2)`` of eq. 17 (``a_rr, a_phiphi``)."""
    s2 = sigma * sigma
    return s2 + 0.0 * r, s2 / (r * r)


def world_to_vehicle_frame(vx: T, vy: T, theta: T | float, *, xp: Any = NUMPY) -> tuple[T, T]:
    """Rotate a world-frame vector into the vehicle frame (forward, left); ``theta`` may be
    one heading for a whole array of vectors."""
    c = xp.cos(theta)
    s = xp.sin(theta)
    return c * vx + s * vy, -s * vx + c * vy
