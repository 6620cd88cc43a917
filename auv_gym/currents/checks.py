"""Input checks of :meth:`auv_gym.currents.CurrentBank.velocity`: a fast test and the
slow one that names what is wrong."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from auv_gym.currents.torus import N_SYMMETRIES

#: Unsigned integer type of each signed integer size (for one-reduction range checks).
_UNSIGNED = {1: np.uint8, 2: np.uint16, 4: np.uint32, 8: np.uint64}


def batch_ok(
    size: int,
    index: NDArray[np.integer],
    shift_x: NDArray[np.floating],
    shift_y: NDArray[np.floating],
    symmetry: NDArray[np.integer],
    x: NDArray[np.floating],
    y: NDArray[np.floating],
) -> bool:
    """Fast validity test: attribute checks and two reductions, no messages."""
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
        return bool(iu.max() < size) and bool(su.max() < N_SYMMETRIES)
    except (AttributeError, KeyError):
        return False


def check_batch(
    size: int,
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
            raise ValueError(f"{name} must have the shape of index {shape}; got shape {a.shape}")
    for name, a, hi in (("index", index, size), ("symmetry", symmetry, N_SYMMETRIES)):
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
