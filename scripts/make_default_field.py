"""Regenerate the shipped synthetic default field ``auv_gym/data/default_field.npz``.

    python scripts/make_default_field.py [--out PATH] [--seed 2012] [--resolution 0.025]

The recipe is :func:`auv_gym.fields.make_california_field` (its docstring says exactly how
the field is made); land comes from ``global-land-mask`` (``pip install 'auv_gym[data]'``).
The same arguments give the same file contents.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from auv_gym.fields import (
    CALIFORNIA_RESOLUTION,
    CALIFORNIA_SEED,
    CALIFORNIA_TILT_HEIGHT,
    DEFAULT_FIELD_FILE,
    make_california_field,
)

DEFAULT_OUT = Path(__file__).resolve().parents[1] / "auv_gym" / "data" / DEFAULT_FIELD_FILE


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output .npz path")
    ap.add_argument(
        "--seed", type=int, default=CALIFORNIA_SEED, help="seed of the background relief"
    )
    ap.add_argument(
        "--resolution", type=float, default=CALIFORNIA_RESOLUTION, help="grid step, degrees"
    )
    ap.add_argument(
        "--tilt-height",
        type=float,
        default=CALIFORNIA_TILT_HEIGHT,
        help="height of the paper's covariance-50 Gaussian, relative to the peak",
    )
    args = ap.parse_args()
    field = make_california_field(
        resolution=args.resolution, seed=args.seed, tilt_height=args.tilt_height
    )
    # float32 halves the file; the recipe is smooth, so nothing is lost at this resolution.
    field.to_npz(args.out, dtype=np.float32)
    print(f"wrote {args.out} ({args.out.stat().st_size / 1024:.0f} KiB): {field!r}")
    print(
        f"start {field.metadata['start']}, end {field.metadata['end']}, land fraction "
        f"{field.land.mean():.3f}, peak {field.peak.tolist()}"
    )


if __name__ == "__main__":
    main()
