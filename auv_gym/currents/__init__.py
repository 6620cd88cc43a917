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
derivatives).

``k_L`` differs from the SE kernel only by the periodic images: for a separation ``d`` with
``|d_x|, |d_y| <= L - D``, ``|k_L(d) - k(d)| <= A (4 e + 4 e^2)`` with
``e = exp(-D^2 / (2 l^2)) / (1 - exp(-L D / l^2))`` (each axis has images at distances
``>= D`` on one side and ``>= L`` on the other); ``D = 7.6 l`` gives ``<= 1.2e-12 A``.
So on any mission area of extent at most ``L - 7.6 l`` per axis (default: 12.8 - 0.76 =
12.04 map units) the sampled field *is* the paper's GP to 1e-12; farther apart, points see
the field repeat with period ``L`` (it stays smooth and continuous everywhere).
A bank needs ``L >= 8 l``: on a narrower torus the images carry off the gradient variance
(the RMS speed is 0.79x the configured one at ``L = 2.56 l``, 0.001x at ``L = l``); at
``L >= 8 l`` it is exact to 1e-12 (:func:`~auv_gym.currents.torus.check_bank_grid`).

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

from auv_gym.currents.bank import CurrentBank, clear_bank_cache
from auv_gym.currents.torus import (
    FIELD_MODELS,
    IMAGE_REACH,
    N_SYMMETRIES,
    PLACEMENT_DRAWS,
    SPECTRUM_NEGATIVE_TOL,
    SYMMETRIES,
    FieldModel,
    Placement,
    sample_periodic_gp,
    sample_periodic_gp_with_gradient,
    symmetry_matrix,
    torus_kernel,
    torus_spectrum,
    wrapped_kernel_1d,
)

__all__ = [
    "FIELD_MODELS",
    "IMAGE_REACH",
    "N_SYMMETRIES",
    "PLACEMENT_DRAWS",
    "SPECTRUM_NEGATIVE_TOL",
    "SYMMETRIES",
    "CurrentBank",
    "FieldModel",
    "Placement",
    "clear_bank_cache",
    "sample_periodic_gp",
    "sample_periodic_gp_with_gradient",
    "symmetry_matrix",
    "torus_kernel",
    "torus_spectrum",
    "wrapped_kernel_1d",
]
