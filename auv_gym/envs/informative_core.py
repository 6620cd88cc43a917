"""The batched state and step of ``AUVInformative-v0`` (MODEL.md §6), shared by the single
and the vector env (the single env is this core with one vehicle, so the two agree by
construction).

Measurement sites are kept in a ``(n, capacity, 2)`` array with a count per vehicle; a
step tests every vehicle against its last site and only the few farther than ``D_R`` from
it against all their sites, in one array operation (no Python loop over vehicles).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from auv_gym.currents import PLACEMENT_DRAWS, CurrentBank
from auv_gym.dynamics import (
    NUMPY,
    euler_maruyama_step,
    relative_coordinates,
    world_to_vehicle_frame,
    wrap_angle,
)
from auv_gym.envs.informative_config import InformativeConfig
from auv_gym.envs.informative_fields import FieldBank, draw_endpoints, draw_field
from auv_gym.envs.informative_obs import Observer

RUNNING, REACHED, LAND, OUT, BUDGET = 0, 1, 2, 3, 4
REASONS = np.array(["", "reached", "land", "out_of_bounds", "budget"], dtype=object)
#: Coordinates of unused site slots: far from every position, so never the nearest.
_FAR = 1e30


class InformativeCore:
    """``n`` vehicles' state; ``reset_one`` starts an episode, ``step`` advances all."""

    def __init__(
        self, n: int, config: InformativeConfig, fields: FieldBank, endpoints: Any
    ) -> None:
        self.n, self.config, self.fields = n, config, fields
        self.phys = phys = config.physics
        self.currents = CurrentBank.from_config(phys)
        self.fixed = (
            None if endpoints is None else (np.asarray(endpoints[0]), np.asarray(endpoints[1]))
        )
        self.observer = Observer(n, config, fields)
        self.rngs: list[np.random.Generator] = [np.random.default_rng() for _ in range(n)]
        self.noise_states: list[Any] = [None] * n
        z = np.zeros
        self.x, self.y, self.theta, self.cx, self.cy = z(n), z(n), z(n), z(n), z(n)
        self.start, self.end = z((n, 2)), z((n, 2))
        self.field = z(n, dtype=np.intp)
        self.placement = (z(n, dtype=np.int64), z(n), z(n), z(n, dtype=np.int64))
        self.steps = z(n, dtype=np.int64)
        self.reason = z(n, dtype=np.int64)
        self.total, self.pending, self.count = z(n), z(n), z(n, dtype=np.int64)
        self.sites = np.full((n, 16, 2), _FAR)
        self.last = np.full((n, 2), _FAR)  # each vehicle's newest site (sites[i, count - 1])
        self.ar = np.arange(n)
        c = phys.noise_chunk
        self.noise = z((n, c, phys.n_substeps, 2))
        self.noise_pos = np.full(n, c, dtype=np.int64)
        self._row0 = self.ar * c  # each vehicle's first noise row

    # -- reset ----------------------------------------------------------------------------
    def reset_one(self, i: int, heading: float | None = None) -> None:
        """Start sub-environment ``i``'s next episode (see :meth:`reset_many`)."""
        self.reset_many(np.array([i]), None if heading is None else [heading])

    def reset_many(self, idx: NDArray[np.intp], headings: Any = None) -> None:
        """Start the next episode of each sub-environment in ``idx`` from its own generator
        (MODEL.md §6 order: field and endpoints, heading, current placement; then the
        noise); ``headings`` (one per entry, or ``None``) replace the drawn headings."""
        field, x, y = self._restart(idx, headings)
        self.total[idx] = self.pending[idx] = self.fields.value(field, x, y)
        self.cx[idx], self.cy[idx] = self._current(idx)
        self.observer.restart(idx, field)
        self.observer.add_sites(idx, x, y)

    def _restart(self, idx: NDArray[np.intp], headings: Any) -> tuple[Any, Any, Any]:
        """The draws and the state of a restart, all but the start's gain, current and
        raster; returns the vehicles' field index and start ``x, y``."""
        fixed = self.fixed
        for m, i in enumerate(idx):
            rng = self.rngs[i]
            if fixed is None:
                index, s, e = draw_endpoints(rng, self.fields, self.config)
            else:  # the same draws, without building endpoints that would be discarded
                index, (s, e) = draw_field(rng, self.fields), fixed
            drawn = float(rng.uniform(-math.pi, math.pi))
            if self.currents is not None:
                for arr, val in zip(self.placement, self.currents.draw_placement(rng), strict=True):
                    arr[i] = val
            else:
                rng.random(PLACEMENT_DRAWS)
            self.noise_states[i] = rng.bit_generator.state
            self.field[i] = index
            self.start[i], self.end[i] = s, e
            self.theta[i] = drawn if headings is None else headings[m]
        self.theta[idx] = wrap_angle(self.theta[idx])
        start = self.start[idx]
        x, y = start[:, 0], start[:, 1]
        self.x[idx], self.y[idx] = x, y
        self.steps[idx] = 0
        self.reason[idx] = RUNNING
        self.noise_pos[idx] = self.phys.noise_chunk
        self.sites[idx] = _FAR
        self.sites[idx, 0] = start
        self.last[idx] = start
        self.count[idx] = 1
        return self.field[idx], x, y

    def _current(self, idx: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        if self.currents is None:
            return np.zeros(np.size(idx)), np.zeros(np.size(idx))
        pi, sx, sy, sym = (a[idx] for a in self.placement)
        return self.currents.velocity(pi, sx, sy, sym, self.x[idx], self.y[idx], check=False)

    # -- step -----------------------------------------------------------------------------
    def step(
        self, u: NDArray[np.float64], active: NDArray[np.bool_], restart: Any = None
    ) -> NDArray[np.float64]:
        """Advance every vehicle and set ``reason``; returns the rewards.

        ``restart``: indices of vehicles that start their next episode instead (the vector
        env's autoreset; ``active`` false for them, so they draw no noise): they are
        advanced, measure nothing, restart from their generators as :meth:`reset_many`
        would, and get reward 0. Their start's gain, the new sites' gains and the
        currents are looked up together with the others' (one call each, not two).
        """
        phys = self.phys
        self._advance(u, active)
        failed = self._check_failures()
        ok = ~failed
        if restart is not None:
            ok[restart] = False
        new = self._new_sites(ok)
        reached = np.hypot(self.end[:, 0] - self.x, self.end[:, 1] - self.y) <= phys.delta
        reached &= ok
        self.reason[reached] = REACHED
        ok &= ~reached
        budget = self.steps >= self.config.max_steps
        budget &= ok
        self.reason[budget] = BUDGET
        failed |= budget
        sites, gains = self._restart_and_look_up(new, restart)
        gain = np.zeros(self.n)
        gain[new] = gains[: new.size]
        self.total[new] += gains[: new.size]
        reward = gain + self.pending
        self.pending[:] = 0.0
        reward -= np.where(failed, self.total, 0.0)  # x - 0.0 is x, bit for bit
        lam = self.config.energy_weight
        if lam:
            reward -= lam * (1.0 + phys.epsilon * u * u) * phys.dt
        if restart is not None:
            self._settle_restart(restart, gains[new.size :], reward)
        if sites.size:
            self.observer.add_sites(sites, self.x[sites], self.y[sites])
        if self.currents is not None:
            pi, sx, sy, sym = self.placement
            self.cx, self.cy = self.currents.velocity(pi, sx, sy, sym, self.x, self.y, check=False)
        return reward

    def _advance(self, u: NDArray[np.float64], active: NDArray[np.bool_]) -> None:
        """Every vehicle's substeps under action ``u`` (noise drawn for ``active`` ones),
        with the currents at each substep's position; one more step counted."""
        phys = self.phys
        noise = self._next_noise(active)
        x, y, th = self.x, self.y, self.theta
        for s in range(phys.n_substeps):
            x, y, th = euler_maruyama_step(
                x, y, th, u, self.cx, self.cy, noise[:, s, 0], noise[:, s, 1],
                v=phys.v, sigma=phys.sigma, rho_min=phys.rho_min, dt=phys.substep_dt, xp=NUMPY,
            )  # fmt: skip
            if self.currents is not None and s < phys.n_substeps - 1:
                pi, sx, sy, sym = self.placement
                self.cx, self.cy = self.currents.velocity(pi, sx, sy, sym, x, y, check=False)
        self.x, self.y, self.theta = x, y, wrap_angle(th)
        self.steps += 1

    def _restart_and_look_up(
        self, new: NDArray[np.intp], restart: Any
    ) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
        """The autoreset: ``restart``'s vehicles start their next episode (as
        :meth:`reset_many` would). Returns the vehicles whose gain :meth:`step` needs,
        ``new`` (new sites) then ``restart`` (their start), and those gains, looked up in
        one call."""
        if restart is None:
            sites = new
        else:
            sites = np.concatenate((new, restart))
            self._restart(restart, None)
        if not sites.size:
            return sites, np.zeros(0)
        return sites, self.fields.value(self.field[sites], self.x[sites], self.y[sites])

    def _settle_restart(
        self, restart: Any, start_gain: NDArray[np.float64], reward: NDArray[np.float64]
    ) -> None:
        """The autoreset's bookkeeping once the step's rewards are set: the restarted
        vehicles' start gain is their new episode's total and pending reward (paid on
        their next step), their reward now is 0, and their map restarts."""
        self.total[restart] = self.pending[restart] = start_gain
        reward[restart] = 0.0
        self.observer.restart(restart, self.field[restart])

    def _check_failures(self) -> NDArray[np.bool_]:
        x, y = self.x, self.y
        out = ~self.fields.inside(x, y)
        self.reason[out] = OUT
        land = self.fields.land_inside(self.field, x, y) & ~out
        if land.any():
            r = self.config.harbour_radius
            near = (np.hypot(x - self.start[:, 0], y - self.start[:, 1]) <= r) | (
                np.hypot(x - self.end[:, 0], y - self.end[:, 1]) <= r
            )
            land &= ~near
            self.reason[land] = LAND
        return out | land

    def _new_sites(self, ok: NDArray[np.bool_]) -> NDArray[np.intp]:
        """Record a site where an ``ok`` vehicle's new position is farther than ``d_r`` from
        every site; returns those vehicles (their gain and raster are the caller's)."""
        d_r = self.config.d_r
        last = self.last
        far = np.hypot(self.x - last[:, 0], self.y - last[:, 1]) > d_r
        far &= ok
        idx = np.flatnonzero(far)
        if idx.size == 0:
            return idx
        x, y = self.x[idx], self.y[idx]
        count = self.count[idx]
        s = self.sites[idx, : int(count.max())]
        d = np.hypot(s[..., 0] - x[:, None], s[..., 1] - y[:, None])
        fresh = d.min(axis=1) > d_r
        new = idx[fresh]
        if new.size == 0:
            return new
        x, y, count = x[fresh], y[fresh], count[fresh]
        if int(count.max()) >= self.sites.shape[1]:
            grown = np.full((self.n, 2 * self.sites.shape[1], 2), _FAR)
            grown[:, : self.sites.shape[1]] = self.sites
            self.sites = grown
        p = np.stack((x, y), axis=1)
        self.sites[new, count] = p
        self.count[new] = count + 1
        self.last[new] = p
        return new

    def _next_noise(self, active: NDArray[np.bool_]) -> NDArray[np.float64]:
        phys = self.phys
        c = phys.noise_chunk
        exhausted = np.flatnonzero((self.noise_pos >= c) & active)
        if exhausted.size:
            shape = (c, phys.n_substeps, 2)
            for i in exhausted:
                self.noise[i] = self.rngs[i].standard_normal(c * phys.n_substeps * 2).reshape(shape)
            self.noise_pos[exhausted] = 0
        rows = np.minimum(self.noise_pos, c - 1)
        rows += self._row0
        self.noise_pos += 1
        return self.noise.reshape(self.n * c, phys.n_substeps, 2).take(rows, axis=0)

    # -- observation ----------------------------------------------------------------------
    def state_features(self) -> tuple[NDArray[np.float64], ...]:
        """The 9 state entries' columns ``(n,)`` each: r, phi, time left, current (forward,
        left) / v, position in the box, cos and sin of the heading (MODEL.md §6)."""
        r, phi = relative_coordinates(self.x, self.y, self.theta, self.end[:, 0], self.end[:, 1])
        cf, cl = world_to_vehicle_frame(self.cx, self.cy, self.theta)
        x0, x1, y0, y1 = self.fields.bounds
        left = 1.0 - self.steps / self.config.max_steps
        v = self.phys.v
        return (r, phi, left, cf / v, cl / v, (self.x - x0) / (x1 - x0), (self.y - y0) / (y1 - y0),
                np.cos(self.theta), np.sin(self.theta))  # fmt: skip

    def observe(self, copy: bool = True) -> Any:
        return self.observer.observe(self.state_features(), self.x, self.y, self.theta, copy)
