"""Exact Gaussian-process sampling on the periodic grid, the D4 symmetries and the one
bilinear interpolation (see :mod:`auv_gym.currents` for the model and its derivation)."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from auv_gym.validation import check_int, check_range

FieldModel = Literal["gradient", "stream"]
FIELD_MODELS: tuple[str, ...] = ("gradient", "stream")

#: Uniform draws consumed by :meth:`~auv_gym.currents.CurrentBank.draw_placement` (always
#: exactly this many).
PLACEMENT_DRAWS = 4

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
def check_grid(n: int, spacing: float, length_scale: float) -> tuple[int, float, float]:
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
    n, spacing, length_scale = check_grid(n, spacing, length_scale)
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
    n, spacing, length_scale = check_grid(n, spacing, length_scale)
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


def wavenumbers(n: int, spacing: float) -> NDArray[np.float64]:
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


def sqrt_scaled_spectrum(
    n: int, spacing: float, amplitude: float, length_scale: float
) -> NDArray[np.float64]:
    lam = torus_spectrum(n, spacing, amplitude, length_scale)
    out: NDArray[np.float64] = np.sqrt(lam / (n * n))
    return out


def check_rng(rng: object) -> None:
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


def pair_ffts(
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


def iter_fields(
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
        ys = pair_ffts(root, kappa, rng_for_pair(p), potential=potential, gradient=gradient)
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
    check_rng(rng)
    n_fields = check_int("n_fields", n_fields, 1)
    root = sqrt_scaled_spectrum(n, spacing, amplitude, length_scale)
    kappa = wavenumbers(n, spacing)
    n = root.shape[0]
    out = [np.empty((n_fields, n, n)) for _ in range(3 if gradient else 1)]
    for i, parts in iter_fields(
        root, kappa, lambda p: rng, n_fields, potential=True, gradient=gradient
    ):
        for dest, part in zip(out, parts, strict=True):
            dest[i] = part
    return out[0], (out[1] if gradient else None), (out[2] if gradient else None)


def bilinear(c00: Any, c01: Any, c10: Any, c11: Any, fx: Any, fy: Any) -> Any:
    """Bilinear interpolation in a cell with corners ``c[iy][ix]`` at fractions
    ``fx``, ``fy`` in ``[0, 1]``: along ``x`` on both rows, then along ``y``.

    The one interpolation of the module: the batched, scalar and potential paths all call
    it (on arrays, Python complex numbers or floats), so they round the same way.
    """
    m0 = (c01 - c00) * fx + c00
    m1 = (c11 - c10) * fx + c10
    return (m1 - m0) * fy + m0
