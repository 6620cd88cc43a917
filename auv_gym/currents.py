"""Gaussian-process ocean currents (MODEL.md §3), sampled exactly and shared by all episodes.

The paper's current is the gradient of a scalar field ``Phi`` drawn from a Gaussian process
with squared-exponential (SE) covariance

    Cov(Phi(p), Phi(q)) = A exp(-|p - q|^2 / (2 l^2))          (paper: exp(-50 |d|^2), l = 0.1)

and ``c = grad Phi`` (model ``"gradient"``). The divergence-free variant (model
``"stream"``) draws a stream function ``Psi`` from the same process and takes
``c = (dPsi/dy, -dPsi/dx)``. Each gradient component has variance ``A / l^2``, so the RMS
speed is ``sqrt(E|c|^2) = sqrt(2 A) / l`` for both models (``AUVConfig.current_amplitude``
inverts this).

Exact sampling on a torus
-------------------------
Fields are sampled on a periodic ``n x n`` grid of spacing ``h`` (a torus of side
``L = n h``). On the torus the SE kernel is wrapped over the periodic images,

    k_L(d) = A g(d_x) g(d_y),     g(s) = sum_m exp(-(s + m L)^2 / (2 l^2)),

whose covariance matrix on the nodes is block-circulant with circulant blocks (BCCB), so it
is diagonalised by the 2-D DFT: its eigenvalues are ``lambda = A ghat(k_y) ghat(k_x)``,
``ghat`` the DFT of ``g`` on the nodes (:func:`torus_spectrum`). With ``W = sqrt(lambda/N)
(xi_1 + i xi_2)``, ``xi`` independent standard normal, ``Y = FFT2(W)`` has ``Re Y`` and
``Im Y`` two *independent exact* samples with covariance ``k_L`` on the nodes (Dietrich &
Newsam 1997, circulant embedding; here the torus is the model, so no embedding is needed).
One complex FFT gives a pair of potentials; a pair's currents take two (``x`` and ``y``
derivatives), about 20 ms at ``512 x 512``.

``k_L`` differs from the SE kernel only by the periodic images: for a separation ``d`` with
``|d_x|, |d_y| <= L - D``, ``|k_L(d) - k(d)| <= A (4 e + 4 e^2)`` with
``e = exp(-D^2 / (2 l^2)) / (1 - exp(-L D / l^2))`` (each axis has images at distances
``>= D`` on one side and ``>= L`` on the other); ``D = 7.6 l`` gives ``<= 1.2e-12 A``.
So on any mission area of extent at most ``L - 7.6 l`` per axis (default: 12.8 - 0.76 =
12.04 map units) the sampled field *is* the paper's GP to 1e-12; farther apart, points see
the field repeat with period ``L`` (it stays smooth and continuous everywhere).

Gradient and interpolation
--------------------------
The current at the nodes is the exact gradient of the field's trigonometric interpolant
(spectral derivative: multiply mode ``k`` by ``-i kappa``; the Nyquist mode's derivative
vanishes on the nodes), so it has no finite-difference error. Between nodes the current is
interpolated bilinearly, with periodic wrap. The grid must resolve the kernel
(``h <= l / 2``; the default ``h = l / 4`` leaves spectral aliasing of order
``exp(-pi^2 l^2 / (2 h^2)) ~ 1e-34``).

Bank and placements (memory)
----------------------------
A :class:`CurrentBank` holds ``B`` fields, sampled once from ``current_bank_seed`` and
shared by every episode and sub-environment (:meth:`CurrentBank.from_config` caches banks by
the config fields that define them). Each episode draws a :class:`Placement` -- a field
index ``i``, a shift ``s`` uniform on the torus and one of the 8 symmetries ``g`` of the
square (the dihedral group D4) -- and sees

    c_ep(p) = g^T c_i(g p + s).

This is again a sample of the same process: ``g`` is orthogonal and the kernel isotropic
and stationary, so ``Phi_ep(p) = Phi(g p + s)`` has the same covariance, and its gradient is
``g^T (grad Phi)(g p + s)``. For the stream model, ``g^T J = det(g) J g^T`` with ``J`` the
rotation by -90 deg, so ``c_ep`` is the stream current of ``Psi_ep(p) = det(g) Psi(g p + s)``,
again a sample of the same (centred, hence sign-symmetric) process. A 16-field 512^2 bank
takes 34 MB however many environments use it.

Storage: node currents are kept as ``complex64`` ``c_x + i c_y`` (exactly two float32s per
node) in an ``(B, n + 1, n + 1)`` array whose last row and column repeat the first (periodic
padding), indexed ``[field, iy, ix]``; one gather per cell corner fetches both components and
no index needs a second wrap.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from auv_gym.validation import check_choice, check_int, check_range

if TYPE_CHECKING:
    from auv_gym.config import AUVConfig

FieldModel = Literal["gradient", "stream"]
FIELD_MODELS: tuple[str, ...] = ("gradient", "stream")

#: Uniform draws consumed by :meth:`CurrentBank.draw_placement` (always exactly this many).
PLACEMENT_DRAWS = 4

#: Unsigned integer type of each signed integer size (for one-reduction range checks).
_UNSIGNED = {1: np.uint8, 2: np.uint16, 4: np.uint32, 8: np.uint64}

#: Number of symmetries of the square (the dihedral group D4).
N_SYMMETRIES = 8

#: Images of the kernel kept on each side when wrapping: terms beyond ``IMAGE_REACH``
#: length scales are below exp(-IMAGE_REACH^2 / 2) ~ 1e-348, i.e. exactly zero in float64.
IMAGE_REACH = 40.0

#: Relative tolerance for negative round-off in the torus spectrum.
SPECTRUM_NEGATIVE_TOL = 1e-12


def _symmetry_matrix(s: int) -> tuple[int, int, int, int]:
    """Entries ``(g00, g01, g10, g11)`` of the D4 element number ``s`` (0..7).

    ``g = R^(s mod 4) F^(s // 4)`` with ``R`` the rotation by +90 deg and ``F = diag(1, -1)``.
    """
    r = [[1, 0], [0, 1]]
    rot = [[0, -1], [1, 0]]
    for _ in range(s % 4):
        r = [
            [rot[0][0] * r[0][0] + rot[0][1] * r[1][0], rot[0][0] * r[0][1] + rot[0][1] * r[1][1]],
            [rot[1][0] * r[0][0] + rot[1][1] * r[1][0], rot[1][0] * r[0][1] + rot[1][1] * r[1][1]],
        ]
    if s >= 4:
        r = [[r[0][0], -r[0][1]], [r[1][0], -r[1][1]]]
    return r[0][0], r[0][1], r[1][0], r[1][1]


#: ``SYMMETRIES[s]`` = ``(g00, g01, g10, g11)`` as floats.
SYMMETRIES: tuple[tuple[float, float, float, float], ...] = tuple(
    tuple(float(e) for e in _symmetry_matrix(s))  # type: ignore[misc]
    for s in range(N_SYMMETRIES)
)


def symmetry_matrix(symmetry: int) -> NDArray[np.float64]:
    """The ``2 x 2`` orthogonal matrix ``g`` of D4 element ``symmetry`` in ``0..7``.

    Elements 0–3 are rotations by 0, 90, 180, 270 degrees; 4–7 are those rotations applied
    after the reflection ``y -> -y`` (determinant -1).
    """
    check_int("symmetry", symmetry, 0, N_SYMMETRIES - 1)
    return np.array(SYMMETRIES[symmetry]).reshape(2, 2)


class Placement(NamedTuple):
    """Where an episode sits in the bank: ``c_ep(p) = g^T c_field(g p + s)``.

    A plain tuple ``(field index, shift_x, shift_y, symmetry)`` works wherever a placement
    is expected.
    """

    field: int
    """Field index in ``[0, bank size)``."""
    shift_x: float
    """``s_x`` in ``[0, L)``, map units."""
    shift_y: float
    """``s_y`` in ``[0, L)``, map units."""
    symmetry: int
    """D4 element in ``0..7`` (see :func:`symmetry_matrix`)."""


# -- sampling on the torus --------------------------------------------------------------------
def _check_grid(n: int, spacing: float, length_scale: float) -> tuple[int, float, float]:
    """Checked ``(n, spacing, length_scale)``: ``n`` even, ``0 < h <= l / 2``, ``n h >= l``.

    The torus must be at least one length scale wide, so that at most
    ``IMAGE_REACH + 2`` images per side enter the wrapped kernel (memory stays ``O(n)``).
    """
    n = check_int("n", n, 2, even=True)
    length_scale = check_range("length_scale", length_scale, 0.0, None, lo_open=True)
    spacing = check_range("spacing", spacing, 0.0, 0.5 * length_scale, lo_open=True)
    if n * spacing < length_scale:
        raise ValueError(
            f"n * spacing (the torus side) must be >= length_scale = {length_scale}; "
            f"got {n} * {spacing} = {n * spacing}"
        )
    return n, spacing, length_scale


def wrapped_kernel_1d(n: int, spacing: float, length_scale: float) -> NDArray[np.float64]:
    """Per-axis factor ``g(j h) = sum_m exp(-(j h + m L)^2 / (2 l^2))``, ``j = 0..n-1``.

    The torus covariance is ``A g(d_x) g(d_y)`` (separable). Shape ``(n,)``.
    """
    n, spacing, length_scale = _check_grid(n, spacing, length_scale)
    period = n * spacing
    m_max = math.ceil(IMAGE_REACH * length_scale / period) + 1
    d = spacing * np.arange(n, dtype=np.float64)
    images = period * np.arange(-m_max, m_max + 1, dtype=np.float64)
    s = d[:, None] + images[None, :]
    out: NDArray[np.float64] = np.exp(-(s * s) / (2.0 * length_scale**2)).sum(axis=1)
    return out


def torus_kernel(
    dx: ArrayLike, dy: ArrayLike, *, n: int, spacing: float, amplitude: float, length_scale: float
) -> NDArray[np.float64]:
    """The wrapped SE covariance ``k_L(d) = A g(d_x) g(d_y)`` at arbitrary separations.

    Reference for tests and documentation (the sampler uses the node values only).
    """
    n, spacing, length_scale = _check_grid(n, spacing, length_scale)
    amplitude = check_range("amplitude", amplitude, 0.0, None)
    period = n * spacing
    m_max = math.ceil(IMAGE_REACH * length_scale / period) + 1
    images = period * np.arange(-m_max, m_max + 1, dtype=np.float64)

    def g(s: NDArray[np.float64]) -> NDArray[np.float64]:
        z = s[..., None] + images
        out: NDArray[np.float64] = np.exp(-(z * z) / (2.0 * length_scale**2)).sum(axis=-1)
        return out

    return amplitude * g(np.asarray(dx, dtype=np.float64)) * g(np.asarray(dy, dtype=np.float64))


def torus_spectrum(
    n: int, spacing: float, amplitude: float, length_scale: float
) -> NDArray[np.float64]:
    """Eigenvalues ``lambda[k_y, k_x] = A ghat(k_y) ghat(k_x)`` of the BCCB torus covariance.

    ``ghat = DFT(wrapped_kernel_1d)``; mathematically ``ghat > 0`` (a sum of aliased
    Gaussians). Round-off negatives are asserted to be ``>= -1e-12 max`` and clipped to 0.
    Shape ``(n, n)``, in :func:`numpy.fft.fft2` order.
    """
    check_range("amplitude", amplitude, 0.0, None)
    g = wrapped_kernel_1d(n, spacing, length_scale)
    ghat = np.fft.fft(g).real
    top = float(ghat.max())
    low = float(ghat.min())
    if low < -SPECTRUM_NEGATIVE_TOL * top:  # pragma: no cover - would be a bug
        raise AssertionError(f"torus spectrum has a negative eigenvalue {low} (max {top})")
    ghat = np.clip(ghat, 0.0, None)
    out: NDArray[np.float64] = amplitude * np.outer(ghat, ghat)
    return out


def _wavenumbers(n: int, spacing: float) -> NDArray[np.float64]:
    """Angular wavenumbers ``2 pi k / L`` in FFT order, Nyquist set to 0 (derivative use)."""
    kappa = (2.0 * math.pi * np.fft.fftfreq(n, d=spacing)).astype(np.float64)
    kappa[n // 2] = 0.0
    return kappa


def _pair_weights(
    sqrt_scaled: NDArray[np.float64], rng: np.random.Generator
) -> NDArray[np.complex128]:
    """``W = sqrt(lambda / N) (xi_1 + i xi_2)``: one ``standard_normal((2, n, n))`` draw."""
    n = sqrt_scaled.shape[0]
    xi = rng.standard_normal((2, n, n))
    w = np.empty((n, n), dtype=np.complex128)
    w.real = xi[0]
    w.imag = xi[1]
    w *= sqrt_scaled
    return w


def _sqrt_scaled_spectrum(
    n: int, spacing: float, amplitude: float, length_scale: float
) -> NDArray[np.float64]:
    lam = torus_spectrum(n, spacing, amplitude, length_scale)
    out: NDArray[np.float64] = np.sqrt(lam / (n * n))
    return out


def _check_rng(rng: object) -> None:
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator; got {type(rng).__name__}")


def sample_periodic_gp(
    n: int,
    spacing: float,
    amplitude: float,
    length_scale: float,
    rng: np.random.Generator,
    n_fields: int = 1,
) -> NDArray[np.float64]:
    """Exact samples of the SE Gaussian process on the periodic ``n x n`` grid.

    Returns ``Phi`` of shape ``(n_fields, n, n)``, indexed ``[field, iy, ix]`` at nodes
    ``(ix h, iy h)``, with ``Cov(Phi[a], Phi[b]) = k_L(node_a - node_b)`` exactly (see the
    module docstring: ``k_L`` is the SE kernel ``A exp(-|d|^2 / (2 l^2))`` wrapped over the
    periodic images of the torus of side ``L = n h``). Fields come in independent pairs
    (real and imaginary part of one complex FFT); each pair draws
    ``rng.standard_normal((2, n, n))`` once, the same draws as
    :func:`sample_periodic_gp_with_gradient`, so both give the same ``Phi``.

    ``n`` even, ``0 < spacing <= length_scale / 2``, ``amplitude >= 0``.
    """
    phi, _, _ = _sample(n, spacing, amplitude, length_scale, rng, n_fields, gradient=False)
    return phi


def sample_periodic_gp_with_gradient(
    n: int,
    spacing: float,
    amplitude: float,
    length_scale: float,
    rng: np.random.Generator,
    n_fields: int = 1,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Like :func:`sample_periodic_gp`, plus the exact gradient of the trigonometric
    interpolant at the nodes: ``(Phi, dPhi/dx, dPhi/dy)``, each ``(n_fields, n, n)``."""
    phi, gx, gy = _sample(n, spacing, amplitude, length_scale, rng, n_fields, gradient=True)
    assert gx is not None and gy is not None
    return phi, gx, gy


def _pair_ffts(
    root: NDArray[np.float64],
    kappa: NDArray[np.float64],
    rng: np.random.Generator,
    *,
    potential: bool,
    gradient: bool,
) -> list[NDArray[np.complex128]]:
    """One pair's weights ``W`` drawn from ``rng``, then ``FFT2(W)`` (if ``potential``) and
    ``FFT2(-i kappa_x W)``, ``FFT2(-i kappa_y W)`` (if ``gradient``): their real and
    imaginary parts are the pair's two fields and their exact spectral derivatives."""
    w = _pair_weights(root, rng)
    out = [np.fft.fft2(w)] if potential else []
    if gradient:
        # d/dx of exp(-i kappa x) is -i kappa exp(-i kappa x); kappa_x varies along axis 1.
        out.append(np.fft.fft2(w * (-1j * kappa[None, :])))
        out.append(np.fft.fft2(w * (-1j * kappa[:, None])))
    return out


def _iter_fields(
    root: NDArray[np.float64],
    kappa: NDArray[np.float64],
    rng_for_pair: Callable[[int], np.random.Generator],
    n_fields: int,
    *,
    potential: bool,
    gradient: bool,
) -> Iterator[tuple[int, list[NDArray[np.float64]]]]:
    """The one sampling loop: ``(i, [Phi_i, dPhi_i/dx, dPhi_i/dy])`` (the parts asked for)
    for fields ``i = 0 .. n_fields - 1``; pair ``p`` (fields ``2p``, ``2p + 1``) draws its
    weights from ``rng_for_pair(p)``."""
    for p in range((n_fields + 1) // 2):
        ys = _pair_ffts(root, kappa, rng_for_pair(p), potential=potential, gradient=gradient)
        for j, part in ((0, np.real), (1, np.imag)):
            if 2 * p + j < n_fields:
                yield 2 * p + j, [part(y) for y in ys]


def _sample(
    n: int,
    spacing: float,
    amplitude: float,
    length_scale: float,
    rng: np.random.Generator,
    n_fields: int,
    *,
    gradient: bool,
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None, NDArray[np.float64] | None]:
    _check_rng(rng)
    n_fields = check_int("n_fields", n_fields, 1)
    root = _sqrt_scaled_spectrum(n, spacing, amplitude, length_scale)
    kappa = _wavenumbers(n, spacing)
    n = root.shape[0]
    out = [np.empty((n_fields, n, n)) for _ in range(3 if gradient else 1)]
    for i, parts in _iter_fields(
        root, kappa, lambda p: rng, n_fields, potential=True, gradient=gradient
    ):
        for dest, part in zip(out, parts, strict=True):
            dest[i] = part
    return out[0], (out[1] if gradient else None), (out[2] if gradient else None)


def _bilinear(c00: Any, c01: Any, c10: Any, c11: Any, fx: Any, fy: Any) -> Any:
    """Bilinear interpolation in a cell with corners ``c[iy][ix]`` at fractions
    ``fx``, ``fy`` in ``[0, 1]``: along ``x`` on both rows, then along ``y``.

    The one interpolation of the module: the batched, scalar and potential paths all call
    it (on arrays, Python complex numbers or floats), so they round the same way.
    """
    m0 = (c01 - c00) * fx + c00
    m1 = (c11 - c10) * fx + c10
    return (m1 - m0) * fy + m0


# -- the bank ---------------------------------------------------------------------------------
class CurrentBank:
    """``B`` current fields on a shared periodic grid, evaluated through per-episode placements.

    Build one with :meth:`sample` (explicit parameters) or :meth:`from_config` (cached per
    config). Field ``i`` belongs to pair ``i // 2``, sampled from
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
        *,
        model: FieldModel,
        n: int,
        spacing: float,
        amplitude: float,
        length_scale: float,
        size: int,
        seed: int,
    ) -> None:
        model = check_choice("model", model, FIELD_MODELS)  # type: ignore[assignment]
        n, spacing, length_scale = _check_grid(n, spacing, length_scale)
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
        self._root = _sqrt_scaled_spectrum(n, spacing, amplitude, length_scale)
        self._kappa = _wavenumbers(n, spacing)
        self._pair_potential = functools.lru_cache(maxsize=2)(self._compute_pair_potential)

        data = np.empty((size, n + 1, n + 1), dtype=np.complex64)
        for i, (fx, fy) in _iter_fields(
            self._root, self._kappa, self._pair_rng, size, potential=False, gradient=True
        ):
            if model == "gradient":
                cx, cy = fx, fy
            else:  # c = (dPsi/dy, -dPsi/dx)
                cx, cy = fy, -fx
            data[i, :n, :n].real = cx
            data[i, :n, :n].imag = cy
        data[:, n, :n] = data[:, 0, :n]
        data[:, :, n] = data[:, :, 0]
        data.flags.writeable = False
        self._data = data
        self._flat = data.reshape(-1)
        # Corner offsets in the flat array: (iy, ix), (iy, ix+1), (iy+1, ix), (iy+1, ix+1).
        self._corners = np.array([0, 1, n + 1, n + 2], dtype=np.intp)[:, None]
        # Columns per symmetry: rows g00, g10 | g01, g11 (for q = g p) then g00, g01 | g10, g11
        # (for g^T c): each pair of rows is sliced as a (2, N) block.
        tab = np.empty((8, N_SYMMETRIES))
        for s, (g00, g01, g10, g11) in enumerate(SYMMETRIES):
            tab[:, s] = (g00, g10, g01, g11, g00, g01, g10, g11)
        self._table = tab

    # -- construction ---------------------------------------------------------------------
    @classmethod
    def sample(
        cls,
        model: FieldModel = "gradient",
        *,
        n: int = 512,
        spacing: float = 0.025,
        amplitude: float,
        length_scale: float = 0.1,
        size: int = 16,
        seed: int = 0,
    ) -> CurrentBank:
        """Sample a new (uncached) bank; arguments as in :class:`AUVConfig`'s current fields."""
        return cls(
            model=model,
            n=n,
            spacing=spacing,
            amplitude=amplitude,
            length_scale=length_scale,
            size=size,
            seed=seed,
        )

    @classmethod
    def from_config(cls, config: AUVConfig) -> CurrentBank | None:
        """The shared bank for ``config`` (``None`` when it has no current).

        Returns ``None`` for ``current_model == "none"`` or a zero RMS speed: callers skip
        the current entirely (cheaper than evaluating zeros). Otherwise the bank is cached
        by ``(model, amplitude, length scale, grid size, spacing, bank size, seed)``, so
        every environment with the same current settings shares one bank (a few recently
        used banks are kept). Raises ``ValueError`` if the grid does not resolve the kernel
        (``current_grid_spacing > current_length_scale / 2``) or the torus is narrower than
        one length scale (``current_grid_size * current_grid_spacing < current_length_scale``).
        """
        if config.current_model == "none" or config.current_rms_speed == 0.0:
            return None
        if config.current_grid_spacing > 0.5 * config.current_length_scale:
            raise ValueError(
                "current_grid_spacing must be in (0, current_length_scale / 2] = "
                f"(0, {0.5 * config.current_length_scale}] to resolve the kernel; "
                f"got {config.current_grid_spacing!r}"
            )
        side = config.current_grid_size * config.current_grid_spacing
        if side < config.current_length_scale:
            raise ValueError(
                "current_grid_size * current_grid_spacing (the torus side) must be >= "
                f"current_length_scale = {config.current_length_scale}; got {side}"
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

    def _pair_rng(self, pair: int) -> np.random.Generator:
        """The generator of pair ``pair`` (fields ``2 pair``, ``2 pair + 1``), fresh."""
        return np.random.default_rng(self._pair_seeds[pair])

    def _compute_pair_potential(self, pair: int) -> NDArray[np.float64]:
        """``(2, n, n)``: the potentials of the pair's two fields (one FFT)."""
        (yc,) = _pair_ffts(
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
        _check_rng(rng)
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
        if check and not self._batch_ok(index, shift_x, shift_y, symmetry, x, y):
            self._check_batch(index, shift_x, shift_y, symmetry, x, y)  # raises, naming why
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
        # Split re/im into planes once: real arithmetic on long contiguous rows is ~2x
        # faster than complex arithmetic here. comp[corner, r, j], r = 0 (c_x) / 1 (c_y).
        comp = c.view(np.float32).reshape(4, -1, 2).transpose(0, 2, 1).astype(np.float64, order="C")
        e = _bilinear(comp[0], comp[1], comp[2], comp[3], q[0], q[1])  # (2, N) at g p + s
        out = tab[4:6] * e[0]  # g^T c
        out += tab[6:8] * e[1]
        return out[0], out[1]

    def _batch_ok(
        self,
        index: NDArray[np.integer],
        shift_x: NDArray[np.floating],
        shift_y: NDArray[np.floating],
        symmetry: NDArray[np.integer],
        x: NDArray[np.floating],
        y: NDArray[np.floating],
    ) -> bool:
        """Fast validity test (attribute checks and two reductions, ~3 us at N = 1024)."""
        try:
            shape = index.shape
            if (
                len(shape) != 1
                or shape[0] == 0
                or not shape == shift_x.shape == shift_y.shape == symmetry.shape
                or not shape == x.shape == y.shape
            ):
                return False
            # Negative values become huge unsigned ones: one reduction checks both ends.
            iu = index.view(_UNSIGNED[index.dtype.itemsize]) if index.dtype.kind == "i" else index
            su = (
                symmetry.view(_UNSIGNED[symmetry.dtype.itemsize])
                if symmetry.dtype.kind == "i"
                else symmetry
            )
            if iu.dtype.kind != "u" or su.dtype.kind != "u":
                return False
            return bool(iu.max() < self.size) and bool(su.max() < N_SYMMETRIES)
        except (AttributeError, KeyError):
            return False

    def _check_batch(
        self,
        index: NDArray[np.integer],
        shift_x: NDArray[np.floating],
        shift_y: NDArray[np.floating],
        symmetry: NDArray[np.integer],
        x: NDArray[np.floating],
        y: NDArray[np.floating],
    ) -> None:
        arrays = {
            "index": index,
            "shift_x": shift_x,
            "shift_y": shift_y,
            "symmetry": symmetry,
            "x": x,
            "y": y,
        }
        shape = None
        for name, a in arrays.items():
            if not isinstance(a, np.ndarray):
                raise ValueError(f"{name} must be a numpy array; got {type(a).__name__}")
            if a.ndim != 1:
                raise ValueError(f"{name} must be a 1-D array (one entry per point); got {a.shape}")
            if shape is None:
                shape = a.shape
            elif a.shape != shape:
                raise ValueError(
                    f"{name} must have the shape of index {shape}; got shape {a.shape}"
                )
        for name, a, hi in (("index", index, self.size), ("symmetry", symmetry, N_SYMMETRIES)):
            if a.dtype.kind not in "iu":
                raise ValueError(f"{name} must be an integer array; got dtype {a.dtype}")
            if a.size == 0:
                continue
            # Negative values become huge unsigned ones: one reduction checks both ends.
            au = a.view(a.dtype.str.replace("i", "u")) if a.dtype.kind == "i" else a
            if int(au.max()) >= hi:
                raise ValueError(
                    f"{name} must be integers in [0, {hi - 1}]; got values in "
                    f"[{int(a.min())}, {int(a.max())}]"
                )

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
        e = _bilinear(c00, c01, c10, c11, fx, fy)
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
        out: NDArray[np.float64] = _bilinear(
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
        model=model,
        n=n,
        spacing=spacing,
        amplitude=amplitude,
        length_scale=length_scale,
        size=size,
        seed=seed,
    )


def clear_bank_cache() -> None:
    """Forget the banks cached by :meth:`CurrentBank.from_config` (frees their memory)."""
    _cached_bank.cache_clear()
