"""The current's strength over the length scales a bank accepts, and the bank's memory.

Every length scale is either refused, naming the allowed range, or sampled with the
configured RMS speed (Monte Carlo over the bank's fields against the closed form
``rms = sqrt(2 A) / l``); the bank's memory cap counts the peak of its sampling, checked
with ``tracemalloc`` against the real allocations.
"""

from __future__ import annotations

import math
import pickle
import re
import tracemalloc

import numpy as np
import pytest

from auv_gym.config import MAX_BANK_BYTES, AUVConfig, bank_peak_bytes
from auv_gym.currents import CurrentBank, clear_bank_cache

Z = 4.5  # standard errors allowed per Monte Carlo comparison


@pytest.mark.parametrize("model", ["gradient", "stream"])
def test_every_length_scale_is_refused_or_has_the_configured_rms_speed(model: str) -> None:
    """Grid 64 x 0.025 (torus side 1.6): l in [0.05, 0.2] must be accepted with the right
    RMS speed; above, a refusal naming the range. The old code accepted l = 0.5 and 0.8
    and sampled 0.63x and 0.23x of the configured mean square speed."""
    n, h, fields = 64, 0.025, 256
    accepted = []
    for ell in (0.05, 0.11, 0.2, 0.23, 0.5, 0.8, 1.6):
        cfg = AUVConfig(
            current_model=model,  # type: ignore[arg-type]
            current_strength=0.3,
            current_length_scale=ell,
            current_grid_size=n,
            current_grid_spacing=h,
            current_bank_size=fields,
        )
        try:
            bank = CurrentBank.from_config(cfg)
        except ValueError as exc:
            assert ell > n * h / 8, f"l = {ell} refused: {exc}"
            text = str(exc)
            assert "current_length_scale" in text and "current_grid_size" in text
            assert re.search(r"\[0\.05, 0\.2\]", text), text
            continue
        assert bank is not None
        accepted.append(ell)
        c = bank._data[:, :n, :n].astype(np.complex128)
        per_field = (np.abs(c) ** 2).mean(axis=(1, 2))  # |c|^2 averaged over each field
        est = float(per_field.mean())
        se = float(per_field.std(ddof=1) / math.sqrt(fields))
        target = cfg.current_rms_speed**2
        assert abs(est - target) < Z * se, (ell, est / target, se / target)
        assert se < 0.05 * target  # the comparison has power against a 0.8x mean square
        clear_bank_cache()
    assert accepted == [0.05, 0.11, 0.2]


def test_the_default_grid_refuses_a_long_length_scale_naming_the_range() -> None:
    cfg = AUVConfig(current_model="stream", current_length_scale=2.5)
    with pytest.raises(ValueError, match=r"current_length_scale in .*\[0\.05, 1\.6\]"):
        CurrentBank.from_config(cfg)
    with pytest.raises(ValueError, match="torus side"):
        CurrentBank("gradient", n=128, spacing=0.05, amplitude=1e-4, length_scale=0.9)


@pytest.mark.parametrize("model", ["gradient", "stream"])
def test_bank_peak_memory_is_what_the_cap_counts(model: str) -> None:
    """The counted peak covers the measured one and is not far above it (the bank alone,
    what the old check counted, is 0.4x the peak here)."""
    n, size = 256, 5
    tracemalloc.start()
    try:
        CurrentBank(model, n=n, amplitude=1e-5, size=size)  # type: ignore[arg-type]
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    counted = bank_peak_bytes(n, size)
    assert 0.85 * counted <= peak <= counted, (peak / n**2, counted / n**2)
    assert 8 * size * (n + 1) ** 2 < 0.5 * peak


@pytest.mark.parametrize(("n", "size"), [(6000, 8), (8192, 1), (4096, 24)])
def test_config_refuses_a_bank_whose_sampling_peak_exceeds_the_cap(n: int, size: int) -> None:
    """The bank itself fits the cap (the old check accepted these), its sampling does not."""
    assert 8 * size * (n + 1) ** 2 < MAX_BANK_BYTES < bank_peak_bytes(n, size)
    with pytest.raises(ValueError, match="current_grid_size, current_bank_size"):
        AUVConfig(current_grid_size=n, current_bank_size=size)


def test_config_accepts_a_bank_whose_sampling_peak_fits() -> None:
    assert bank_peak_bytes(4096, 23) <= MAX_BANK_BYTES
    assert AUVConfig(current_grid_size=4096, current_bank_size=23).current_bank_size == 23


def test_bank_pickles_to_an_equal_read_only_bank() -> None:
    bank = CurrentBank("stream", n=32, amplitude=1e-4, size=3, seed=4)
    bank.potential(1)  # fill the cache
    copy = pickle.loads(pickle.dumps(bank))
    np.testing.assert_array_equal(copy._data, bank._data)
    assert not copy._data.flags.writeable and not copy._flat.flags.writeable
    np.testing.assert_array_equal(copy.potential(2), bank.potential(2))
    xs = np.linspace(-3.0, 3.0, 7)
    for got, want in zip(
        copy.grid_velocity(2, (0.3, 0.1), 5, xs, xs),
        bank.grid_velocity(2, (0.3, 0.1), 5, xs, xs),
        strict=True,
    ):
        np.testing.assert_array_equal(got, want)
