"""Exact Gaussian-process sampling on the periodic grid, the D4 symmetries and the one
bilinear interpolation (the derivation is in docs/MODEL.md §7.2)."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from typing import Any, Literal, NamedTuple, overload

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

#: Smallest torus side a bank accepts, in length scales: ``n h >= 8 l``. On a narrower
#: torus the wrapped kernel loses the SE kernel's gradient variance (the RMS speed falls
#: to 0.99x at ``L = 4 l``, 0.79x at 2.56 l, 0.001x at ``L = l``); at ``L >= 8 l`` the
#: sampled RMS speed is the configured one to 1e-12 and ``|k_L - k| <= 2 exp(-8) A``
#: (3.4e-4 of the variance) at every separation on the torus.
MIN_TORUS_LENGTH_SCALES = 8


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


def _symmetry_table() -> NDArray[np.float64]:
    """``(8, 8)``, one column per symmetry: rows g00, g10 | g01, g11 (for ``q = g p``) then
    g00, g01 | g10, g11 (for ``g^T c``); each pair of rows is sliced as a ``(2, N)`` block."""
    tab = np.empty((8, N_SYMMETRIES))
    for s, (g00, g01, g10, g11) in enumerate(SYMMETRIES):
        tab[:, s] = (g00, g10, g01, g11, g00, g01, g10, g11)
    tab.flags.writeable = False
    return tab


#: The bank's symmetry table (:func:`_symmetry_table`), read-only.
SYMMETRY_TABLE = _symmetry_table()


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


def check_bank_grid(
    n: int,
    spacing: float,
    length_scale: float,
    names: tuple[str, str, str] = ("n", "spacing", "length_scale"),
) -> None:
    """Refuse a bank grid that does not resolve the kernel (``h > l / 2``) or a torus
    narrower than :data:`MIN_TORUS_LENGTH_SCALES` length scales (``n h < 8 l``), on which
    the sampled field would not have the configured RMS speed. ``names`` are the names of
    ``n``, ``spacing`` and ``length_scale`` in the messages; each message gives the length
    scales this grid allows."""
    n_name, h_name, l_name = names
    k = MIN_TORUS_LENGTH_SCALES
    side = n * spacing
    allowed = (
        f"this grid allows {l_name} in [2 {h_name}, {n_name} * {h_name} / {k}] = "
        f"[{2.0 * spacing}, {side / k}]"
        if 2.0 * spacing <= side / k
        else f"no {l_name} fits a grid of {n} < {2 * k} nodes per side"
    )
    if spacing > 0.5 * length_scale:
        raise ValueError(
            f"{h_name} must be in (0, {l_name} / 2] = (0, {0.5 * length_scale}] to resolve "
            f"the kernel; got {spacing!r} ({allowed})"
        )
    if side < k * length_scale:
        raise ValueError(
            f"{n_name} * {h_name} (the torus side) must be >= {k} * {l_name} = "
            f"{k * length_scale} for the sampled field to keep the squared-exponential "
            f"kernel and its RMS speed; got {n} * {spacing} = {side} ({allowed}; got "
            f"{l_name} = {length_scale!r})"
        )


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
        # In place: no second (n, n) complex buffer per derivative.
        for k in (kappa[None, :], kappa[:, None]):
            d = w * (-1j * k)
            out.append(np.fft.fft2(d, out=d))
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
        del ys  # before the next pair's FFTs: one pair in memory at a time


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


@overload
def bilinear(
    c00: NDArray[np.float64], c01: NDArray[np.float64], c10: NDArray[np.float64],
    c11: NDArray[np.float64], fx: NDArray[np.float64], fy: NDArray[np.float64],
) -> NDArray[np.float64]: ...  # fmt: skip
@overload
def bilinear(c00: complex, c01: complex, c10: complex, c11: complex, fx: float,
             fy: float) -> complex: ...  # fmt: skip
def bilinear(c00: Any, c01: Any, c10: Any, c11: Any, fx: Any, fy: Any) -> Any:
    """Bilinear interpolation in a cell with corners ``c[iy][ix]`` at fractions
    ``fx``, ``fy`` in ``[0, 1]``: along ``x`` on both rows, then along ``y``.

    The one interpolation of the module: the batched and potential paths call it on
    float64 arrays, the scalar path on Python complex corners (``c_x + i c_y``) with float
    fractions, so they round the same way (the overloads type each).
    """
    m0 = (c01 - c00) * fx + c00
    m1 = (c11 - c10) * fx + c10
    return (m1 - m0) * fy + m0
