"""The :class:`CurrentBank`: ``B`` sampled fields shared by every episode, evaluated through
per-episode placements (the model and its derivation: docs/MODEL.md §7.2)."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from auv_gym.config import AUVConfig
from auv_gym.currents.checks import batch_ok, check_batch
from auv_gym.currents.torus import (
    FIELD_MODELS,
    N_SYMMETRIES,
    PLACEMENT_DRAWS,
    SYMMETRIES,
    SYMMETRY_TABLE,
    FieldModel,
    Placement,
    bilinear,
    check_bank_grid,
    check_grid,
    check_rng,
    iter_fields,
    pair_ffts,
    sqrt_scaled_spectrum,
    wavenumbers,
)
from auv_gym.validation import check_choice, check_int, check_range


class CurrentBank:
    """``B`` current fields on a shared periodic grid, evaluated through per-episode placements.

    Build one from explicit parameters (sampled anew) or with :meth:`from_config` (cached
    per config). Field ``i`` belongs to pair ``i // 2``, sampled from
    ``np.random.default_rng(SeedSequence(seed).spawn(...)[i // 2])``, so it depends only on
    the seed, ``i`` and the grid/kernel parameters (not on ``B``), and :meth:`potential` can
    regenerate ``Phi`` / ``Psi`` exactly without storing it.

    Shapes: node arrays are ``(n, n)`` indexed ``[iy, ix]`` at ``(ix h, iy h)``; evaluation
    methods take arrays of one common shape (typically ``(N,)``, one entry per environment).
    The bank is read-only and may be shared freely (:meth:`potential` keeps the two most
    recently used pairs in a :func:`functools.lru_cache`).
    """

    def __init__(
        self,
        model: FieldModel = "gradient",
        *,
        n: int = 512,
        spacing: float = 0.025,
        amplitude: float,
        length_scale: float = 0.1,
        size: int = 16,
        seed: int = 0,
    ) -> None:
        """Sample a new (uncached) bank; arguments as in :class:`AUVConfig`'s current fields."""
        model = check_choice("model", model, FIELD_MODELS)  # type: ignore[assignment]
        n, spacing, length_scale = check_grid(n, spacing, length_scale)
        check_bank_grid(n, spacing, length_scale)
        amplitude = check_range("amplitude", amplitude, 0.0, None)
        size = check_int("size", size, 1)
        seed = check_int("seed", seed, 0)
        self.model: FieldModel = model
        self.n = n
        self.spacing = float(spacing)
        self.amplitude = float(amplitude)
        self.length_scale = float(length_scale)
        self.size = size
        self.seed = seed
        self.period = n * self.spacing
        self._inv_h = 1.0 / self.spacing
        self._stride = n + 1
        self._field_stride = (n + 1) * (n + 1)
        self._pow2 = n & (n - 1) == 0
        self._pair_seeds = np.random.SeedSequence(seed).spawn((size + 1) // 2)
        self._root = sqrt_scaled_spectrum(n, spacing, amplitude, length_scale)
        self._kappa = wavenumbers(n, spacing)
        self._pair_potential = functools.lru_cache(maxsize=2)(self._compute_pair_potential)

        data = np.empty((size, n + 1, n + 1), dtype=np.complex64)
        for i, (fx, fy) in iter_fields(
            self._root, self._kappa, self._pair_rng, size, potential=False, gradient=True
        ):
            if model == "gradient":
                cx, cy = fx, fy
            else:  # c = (dPsi/dy, -dPsi/dx)
                cx, cy = fy, -fx
            data[i, :n, :n].real = cx
            data[i, :n, :n].imag = cy
            del fx, fy, cx, cy  # views of the pair's FFTs: free them before the next pair
        data[:, n, :n] = data[:, 0, :n]
        data[:, :, n] = data[:, :, 0]
        data.flags.writeable = False
        self._data = data
        self._flat = data.reshape(-1)
        # Corner offsets in the flat array: (iy, ix), (iy, ix+1), (iy+1, ix), (iy+1, ix+1).
        self._corners = np.array([0, 1, n + 1, n + 2], dtype=np.intp)[:, None]
        self._table = SYMMETRY_TABLE

    # -- construction ---------------------------------------------------------------------
    @classmethod
    def from_config(cls, config: AUVConfig) -> CurrentBank | None:
        """The shared bank for ``config`` (``None`` when it has no current).

        Returns ``None`` for ``current_model == "none"`` or a zero RMS speed: callers skip
        the current entirely (cheaper than evaluating zeros). Otherwise the bank is cached
        by ``(model, amplitude, length scale, grid size, spacing, bank size, seed)``, so
        every environment with the same current settings shares one bank (a few recently
        used banks are kept). Raises ``ValueError``, giving the allowed length scales, if
        the grid does not resolve the kernel or the torus is narrower than 8 length scales
        (:func:`~auv_gym.currents.torus.check_bank_grid`)."""
        if config.current_model == "none" or config.current_rms_speed == 0.0:
            return None
        check_bank_grid(
            config.current_grid_size,
            config.current_grid_spacing,
            config.current_length_scale,
            ("current_grid_size", "current_grid_spacing", "current_length_scale"),
        )
        return _cached_bank(
            config.current_model,
            config.current_amplitude,
            config.current_length_scale,
            config.current_grid_size,
            config.current_grid_spacing,
            config.current_bank_size,
            config.current_bank_seed,
        )

    def __getstate__(self) -> dict[str, object]:
        """The node currents once, without their flat view and the (unpicklable) cache."""
        state = self.__dict__.copy()
        del state["_flat"], state["_pair_potential"]
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self._data.flags.writeable = False
        self._flat = self._data.reshape(-1)
        self._pair_potential = functools.lru_cache(maxsize=2)(self._compute_pair_potential)

    def _pair_rng(self, pair: int) -> np.random.Generator:
        """The generator of pair ``pair`` (fields ``2 pair``, ``2 pair + 1``), fresh."""
        return np.random.default_rng(self._pair_seeds[pair])

    def _compute_pair_potential(self, pair: int) -> NDArray[np.float64]:
        """``(2, n, n)``: the potentials of the pair's two fields (one FFT)."""
        (yc,) = pair_ffts(
            self._root, self._kappa, self._pair_rng(pair), potential=True, gradient=False
        )
        out = np.stack([yc.real, yc.imag])
        out.flags.writeable = False
        return out

    # -- derived values -------------------------------------------------------------------
    @property
    def rms_speed(self) -> float:
        """RMS current speed ``sqrt(2 A) / l`` of the continuous model (map units / time)."""
        return math.sqrt(2.0 * self.amplitude) / self.length_scale

    @property
    def nbytes(self) -> int:
        """Memory held by the node currents, bytes."""
        return int(self._data.nbytes)

    # -- node values ----------------------------------------------------------------------
    def _check_index(self, index: int) -> None:
        check_int("index", index, 0, self.size - 1)

    def node_currents(self, index: int) -> NDArray[np.float32]:
        """Current of field ``index`` at the nodes, ``(2, n, n)`` float32: ``(c_x, c_y)``."""
        self._check_index(index)
        n = self.n
        block = self._data[index, :n, :n]
        return np.stack([block.real, block.imag]).astype(np.float32)

    def potential(self, index: int) -> NDArray[np.float64]:
        """``Phi`` (gradient model) or ``Psi`` (stream model) of field ``index`` at the nodes.

        ``(n, n)`` float64, regenerated exactly from the field's seed (one FFT), so that
        ``node_currents`` is its spectral gradient (gradient model) or rotated gradient
        ``(dPsi/dy, -dPsi/dx)`` (stream model).
        """
        self._check_index(index)
        out: NDArray[np.float64] = self._pair_potential(index // 2)[index % 2].copy()
        return out

    # -- placements -----------------------------------------------------------------------
    def draw_placement(self, rng: np.random.Generator) -> Placement:
        """A uniformly random field, shift on the torus and D4 symmetry.

        Always consumes exactly :data:`PLACEMENT_DRAWS` (= 4) doubles, ``rng.random(4)``,
        whatever the bank size, so the draws after it do not depend on the bank.
        """
        check_rng(rng)
        u = rng.random(PLACEMENT_DRAWS)
        index = min(int(u[0] * self.size), self.size - 1)
        sym = min(int(u[3] * N_SYMMETRIES), N_SYMMETRIES - 1)
        return Placement(index, float(u[1] * self.period), float(u[2] * self.period), sym)

    # -- evaluation -----------------------------------------------------------------------
    def velocity(
        self,
        index: NDArray[np.integer],
        shift_x: NDArray[np.floating],
        shift_y: NDArray[np.floating],
        symmetry: NDArray[np.integer],
        x: NDArray[np.floating],
        y: NDArray[np.floating],
        *,
        check: bool = True,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Batched ``c_ep(p) = g^T c(g p + s)`` with bilinear interpolation, periodic wrap.

        All six arguments are 1-D arrays of one shape ``(N,)``: entry ``j`` is point (or
        environment) ``j`` with its own placement; use :meth:`placement_velocity` for one
        placement on arrays of any shape. Returns ``(c_x, c_y)``, each ``(N,)`` float64. ``check`` validates the index and symmetry ranges and the shapes (two cheap
        reductions); pass ``check=False`` only with placements from :meth:`draw_placement`.
        Positions must be finite. Gives the same numbers as :meth:`velocity_scalar`.
        """
        if check and not batch_ok(self.size, index, shift_x, shift_y, symmetry, x, y):
            check_batch(self.size, index, shift_x, shift_y, symmetry, x, y)  # raises, naming why
        tab = self._table.take(symmetry, axis=1)
        q = tab[0:2] * x  # (2, N): g p ...
        t = tab[2:4] * y
        q += t
        q[0] += shift_x  # ... + s
        q[1] += shift_y
        q *= self._inv_h  # grid units
        fl = np.floor(q)
        q -= fl  # fractional part in [0, 1]
        i = fl.astype(np.intp)
        if self._pow2:
            i &= self.n - 1
        else:
            i %= self.n
        if index.dtype != np.intp:  # int32 products could overflow on large banks
            index = index.astype(np.intp)
        k = index * self._field_stride
        k += i[1] * self._stride
        k += i[0]
        c = self._flat.take(k + self._corners)  # (4, N) complex64
        # Split re/im into planes once: real arithmetic on long contiguous rows is faster
        # than complex arithmetic here. comp[corner, r, j], r = 0 (c_x) / 1 (c_y).
        comp = c.view(np.float32).reshape(4, -1, 2).transpose(0, 2, 1).astype(np.float64, order="C")
        e = bilinear(comp[0], comp[1], comp[2], comp[3], q[0], q[1])  # (2, N) at g p + s
        out = tab[4:6] * e[0]  # g^T c
        out += tab[6:8] * e[1]
        return out[0], out[1]

    def velocity_scalar(
        self, index: int, shift_x: float, shift_y: float, symmetry: int, x: float, y: float
    ) -> tuple[float, float]:
        """One-point :meth:`velocity` in pure Python arithmetic (the single env's path).

        Same operations in the same order as the batched path, hence the same numbers.
        """
        if not 0 <= index < self.size:
            raise ValueError(f"index must be an integer in [0, {self.size - 1}]; got {index!r}")
        if not 0 <= symmetry < N_SYMMETRIES:
            raise ValueError(f"symmetry must be an integer in [0, 7]; got {symmetry!r}")
        g00, g01, g10, g11 = SYMMETRIES[symmetry]
        ih = self._inv_h
        qx = (g00 * x + g01 * y + shift_x) * ih
        qy = (g10 * x + g11 * y + shift_y) * ih
        flx = math.floor(qx)
        fly = math.floor(qy)
        fx = qx - flx
        fy = qy - fly
        n = self.n
        k = index * self._field_stride + (fly % n) * self._stride + (flx % n)
        item = self._flat.item
        c00 = item(k)
        c01 = item(k + 1)
        c10 = item(k + self._stride)
        c11 = item(k + self._stride + 1)
        e = bilinear(c00, c01, c10, c11, fx, fy)
        ex = e.real
        ey = e.imag
        return g00 * ex + g10 * ey, g01 * ex + g11 * ey

    def placement_velocity(
        self, placement: Placement | Sequence[float], x: ArrayLike, y: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """:meth:`velocity` of one placement at points ``x``, ``y`` of any (common) shape."""
        index, sx, sy, sym = placement
        self._check_index(int(index))
        check_int("symmetry", int(sym), 0, N_SYMMETRIES - 1)
        xa, ya = np.broadcast_arrays(
            np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        )
        shape = xa.shape
        m = xa.size
        cx, cy = self.velocity(
            np.full(m, int(index), dtype=np.intp),
            np.full(m, float(sx)),
            np.full(m, float(sy)),
            np.full(m, int(sym), dtype=np.intp),
            np.ascontiguousarray(xa).reshape(m),
            np.ascontiguousarray(ya).reshape(m),
            check=False,
        )
        return cx.reshape(shape), cy.reshape(shape)

    def grid_velocity(
        self,
        index: int,
        shift: tuple[float, float],
        symmetry: int,
        xs: ArrayLike,
        ys: ArrayLike,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Episode current on the meshgrid of ``xs`` (``(nx,)``) and ``ys`` (``(ny,)``).

        Returns ``(c_x, c_y)`` of shape ``(ny, nx)`` (``np.meshgrid`` ``"xy"`` order, ready
        for ``plt.quiver(xs, ys, cx, cy)``).
        """
        gx, gy = np.meshgrid(np.asarray(xs, dtype=np.float64), np.asarray(ys, dtype=np.float64))
        return self.placement_velocity((index, shift[0], shift[1], symmetry), gx, gy)

    def grid_potential(
        self,
        index: int,
        shift: tuple[float, float],
        symmetry: int,
        xs: ArrayLike,
        ys: ArrayLike,
    ) -> NDArray[np.float64]:
        """Episode potential on the meshgrid of ``xs``, ``ys``: shape ``(ny, nx)``.

        ``Phi_ep(p) = Phi(g p + s)`` (gradient model) or ``Psi_ep(p) = det(g) Psi(g p + s)``
        (stream model), interpolated bilinearly between nodes; its gradient (rotated
        gradient) is the episode current, so its contours are the current's equipotentials
        (streamlines).
        """
        check_int("symmetry", symmetry, 0, N_SYMMETRIES - 1)
        n = self.n
        pot = np.empty((n + 1, n + 1))
        pot[:n, :n] = self.potential(index)
        pot[n, :n] = pot[0, :n]
        pot[:, n] = pot[:, 0]
        g00, g01, g10, g11 = SYMMETRIES[symmetry]
        px, py = np.meshgrid(np.asarray(xs, dtype=np.float64), np.asarray(ys, dtype=np.float64))
        qx = (g00 * px + g01 * py + shift[0]) * self._inv_h
        qy = (g10 * px + g11 * py + shift[1]) * self._inv_h
        flx = np.floor(qx)
        fly = np.floor(qy)
        fx = qx - flx
        fy = qy - fly
        ix = flx.astype(np.intp) % n
        iy = fly.astype(np.intp) % n
        out: NDArray[np.float64] = bilinear(
            pot[iy, ix], pot[iy, ix + 1], pot[iy + 1, ix], pot[iy + 1, ix + 1], fx, fy
        )
        if self.model == "stream":
            out *= g00 * g11 - g01 * g10
        return out

    def __repr__(self) -> str:
        return (
            f"CurrentBank(model={self.model!r}, n={self.n}, spacing={self.spacing}, "
            f"size={self.size}, seed={self.seed}, rms_speed={self.rms_speed:.4g}, "
            f"{self.nbytes / 2**20:.1f} MiB)"
        )


@functools.lru_cache(maxsize=4)
def _cached_bank(
    model: FieldModel,
    amplitude: float,
    length_scale: float,
    n: int,
    spacing: float,
    size: int,
    seed: int,
) -> CurrentBank:
    return CurrentBank(
        model, n=n, spacing=spacing, amplitude=amplitude, length_scale=length_scale, size=size,
        seed=seed,
    )  # fmt: skip


def clear_bank_cache() -> None:
    """Forget the banks cached by :meth:`CurrentBank.from_config` (frees their memory)."""
    _cached_bank.cache_clear()
