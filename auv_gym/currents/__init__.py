"""Gaussian-process ocean currents (MODEL.md §3): a bank of exactly sampled fields on a
periodic grid, shared by every episode, each episode seeing one field through a random shift
and symmetry (:class:`CurrentBank`, :class:`Placement`). The derivation, the accuracy of the
torus and the storage layout are in docs/MODEL.md §7.2.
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
