"""Tests of auv_gym.currents: exact GP sampling on the torus, gradients, placements, paths.

References are independent of the code under test: the SE kernel in closed form, Monte
Carlo means with their standard errors, finite differences with their truncation error,
scipy's periodic linear interpolation, and the dihedral group written out by hand.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import ndimage

from auv_gym.config import AUVConfig
from auv_gym.currents import (
    N_SYMMETRIES,
    PLACEMENT_DRAWS,
    SYMMETRIES,
    CurrentBank,
    Placement,
    clear_bank_cache,
    sample_periodic_gp,
    sample_periodic_gp_with_gradient,
    symmetry_matrix,
    torus_kernel,
)

Z = 4.5  # standard errors allowed per Monte Carlo comparison (a few comparisons per test)


def se_kernel(d2: float, amplitude: float, length_scale: float) -> float:
    return amplitude * math.exp(-d2 / (2.0 * length_scale**2))


def mc_mean(per_field: np.ndarray) -> tuple[float, float]:
    """Mean over independent fields and its standard error."""
    m = len(per_field)
    return float(per_field.mean()), float(per_field.std(ddof=1) / math.sqrt(m))


def small_bank(model: str = "gradient", n: int = 64, size: int = 8, **kw: float) -> CurrentBank:
    return CurrentBank(
        model,  # type: ignore[arg-type]
        n=n,
        spacing=kw.get("spacing", 0.025),
        amplitude=kw.get("amplitude", 0.5 * (0.06 * 0.1) ** 2),
        length_scale=0.1,
        size=size,
        seed=int(kw.get("seed", 0)),
    )


def hand_d4() -> list[np.ndarray]:
    """All 2x2 signed permutation matrices: the symmetry group of the square."""
    out = []
    for perm in ([[1, 0], [0, 1]], [[0, 1], [1, 0]]):
        for sx, sy in itertools.product((1, -1), repeat=2):
            out.append(np.diag([sx, sy]) @ np.array(perm, dtype=float))
    return out


# -- sampling -------------------------------------------------------------------------------
def test_samples_have_the_squared_exponential_covariance() -> None:
    n, h, ell, amp, m = 32, 0.05, 0.1, 2.0, 1200
    phi = sample_periodic_gp(n, h, amp, ell, np.random.default_rng(1), n_fields=m)
    assert phi.shape == (m, n, n)
    mean, se = mc_mean(phi.mean(axis=(1, 2)))
    assert abs(mean) < Z * se
    for lx, ly in [(0, 0), (1, 0), (0, 2), (2, 2), (3, 1), (4, 0)]:
        prod = phi * np.roll(phi, shift=(-ly, -lx), axis=(1, 2))
        est, se = mc_mean(prod.mean(axis=(1, 2)))
        k = se_kernel((lx * h) ** 2 + (ly * h) ** 2, amp, ell)
        # The sample-count bound sqrt((k0^2 + kd^2) / m) is conservative (spatial averaging
        # only reduces the variance); the empirical SE across fields is the sharp one.
        assert se <= math.sqrt((amp**2 + k**2) / m)
        assert abs(est - k) < Z * se, (lx, ly, est, k, se)


def test_small_torus_has_the_wrapped_kernel_with_periodic_images() -> None:
    # L = 0.4 = 4 l: at lag L/2 the image is as close as the point itself, doubling the
    # SE value; the sampler must reproduce the wrapped kernel, not the plain one.
    n, h, ell, amp, m = 8, 0.05, 0.1, 1.0, 6000
    phi = sample_periodic_gp(n, h, amp, ell, np.random.default_rng(2), n_fields=m)
    lag = n // 2
    prod = phi * np.roll(phi, shift=-lag, axis=2)
    est, se = mc_mean(prod.mean(axis=(1, 2)))
    wrapped = float(torus_kernel(lag * h, 0.0, n=n, spacing=h, amplitude=amp, length_scale=ell))
    plain = se_kernel((lag * h) ** 2, amp, ell)
    period = n * h
    images = sum(
        se_kernel((lag * h + mx * period) ** 2 + (my * period) ** 2, amp, ell)
        for mx in range(-5, 6)
        for my in range(-5, 6)
    )
    assert wrapped == pytest.approx(images, rel=1e-14)
    assert wrapped == pytest.approx(2 * plain, rel=2e-3)
    assert abs(est - wrapped) < Z * se
    assert abs(est - plain) > 10 * se


def test_torus_kernel_equals_se_kernel_away_from_images() -> None:
    n, h, ell = 512, 0.025, 0.1
    period = n * h
    d = np.array([0.0, 0.3, 2.0, 6.4, period - 7.6 * ell])
    k = torus_kernel(d, 0.5 * d, n=n, spacing=h, amplitude=1.0, length_scale=ell)
    ref = np.exp(-(d**2 + (0.5 * d) ** 2) / (2 * ell**2))
    np.testing.assert_allclose(k, ref, rtol=0, atol=1.2e-12)


def test_the_two_fields_of_a_pair_are_uncorrelated() -> None:
    n, h, ell, m = 16, 0.05, 0.1, 3000
    phi = sample_periodic_gp(n, h, 1.0, ell, np.random.default_rng(3), n_fields=2 * m)
    a, b = phi[0::2], phi[1::2]
    for lag in (0, 1, 3):
        est, se = mc_mean((a * np.roll(b, -lag, axis=2)).mean(axis=(1, 2)))
        assert abs(est) < Z * se


def test_sampler_gradient_matches_finite_differences_and_phi_is_shared() -> None:
    n, h, ell, amp = 64, 0.025, 0.1, 1.0
    phi, gx, gy = sample_periodic_gp_with_gradient(n, h, amp, ell, np.random.default_rng(4), 3)
    phi2 = sample_periodic_gp(n, h, amp, ell, np.random.default_rng(4), 3)
    np.testing.assert_array_equal(phi, phi2)
    fd_x = (np.roll(phi, -1, axis=2) - np.roll(phi, 1, axis=2)) / (2 * h)
    fd_y = (np.roll(phi, -1, axis=1) - np.roll(phi, 1, axis=1)) / (2 * h)
    trunc = (h**2 / 6) * math.sqrt(15 * amp) / ell**3  # rms of (h^2/6) Phi'''
    for fd, g in ((fd_x, gx), (fd_y, gy)):
        rms = float(np.sqrt(np.mean((fd - g) ** 2)))
        assert 0.7 * trunc < rms < 1.3 * trunc


def test_sampling_is_deterministic_by_seed() -> None:
    a = sample_periodic_gp(16, 0.05, 1.0, 0.1, np.random.default_rng(7), n_fields=3)
    b = sample_periodic_gp(16, 0.05, 1.0, 0.1, np.random.default_rng(7), n_fields=3)
    c = sample_periodic_gp(16, 0.05, 1.0, 0.1, np.random.default_rng(8), n_fields=3)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"n": 15}, "n"),
        ({"n": 0}, "n"),
        ({"spacing": 0.0}, "spacing"),
        ({"spacing": 0.06}, "spacing"),  # > length_scale / 2
        ({"amplitude": -1.0}, "amplitude"),
        ({"length_scale": -0.1}, "length_scale"),
        ({"n_fields": 0}, "n_fields"),
        ({"rng": 3}, "rng"),
    ],
)
def test_sampler_rejects_bad_input(kwargs: dict, field: str) -> None:
    args = {"n": 16, "spacing": 0.05, "amplitude": 1.0, "length_scale": 0.1}
    args.update({k: v for k, v in kwargs.items() if k in args})
    rng = kwargs.get("rng", np.random.default_rng(0))
    with pytest.raises(ValueError, match=field):
        sample_periodic_gp(rng=rng, n_fields=kwargs.get("n_fields", 1), **args)


# -- the bank: statistics and derivatives ---------------------------------------------------
@pytest.mark.parametrize("model", ["gradient", "stream"])
def test_bank_current_variance_gives_the_configured_rms_speed(model: str) -> None:
    cfg = AUVConfig(current_model=model, current_grid_size=64, current_bank_size=64)  # type: ignore[arg-type]
    bank = CurrentBank.from_config(cfg)
    assert bank is not None
    c = np.stack([bank.node_currents(i).astype(np.float64) for i in range(bank.size)])
    per_component = cfg.current_amplitude / cfg.current_length_scale**2  # A / l^2
    for comp in (0, 1):
        est, se = mc_mean((c[:, comp] ** 2).mean(axis=(1, 2)))
        assert abs(est - per_component) < Z * se
    est, se = mc_mean((c**2).sum(axis=1).mean(axis=(1, 2)))
    assert abs(est - cfg.current_rms_speed**2) < Z * se
    assert bank.rms_speed == pytest.approx(cfg.current_rms_speed)


@pytest.mark.parametrize("model", ["gradient", "stream"])
def test_bank_currents_are_the_potential_gradient_to_fd_truncation(model: str) -> None:
    bank = small_bank(model, n=128, size=3)
    h, ell, amp = bank.spacing, bank.length_scale, bank.amplitude
    trunc = (h**2 / 6) * math.sqrt(15 * amp) / ell**3
    for i in range(bank.size):
        pot = bank.potential(i)
        fd_x = (np.roll(pot, -1, axis=1) - np.roll(pot, 1, axis=1)) / (2 * h)
        fd_y = (np.roll(pot, -1, axis=0) - np.roll(pot, 1, axis=0)) / (2 * h)
        cx, cy = bank.node_currents(i).astype(np.float64)
        expect = (fd_x, fd_y) if model == "gradient" else (fd_y, -fd_x)
        for fd, c in zip(expect, (cx, cy), strict=True):
            rms = float(np.sqrt(np.mean((fd - c) ** 2)))
            assert 0.7 * trunc < rms < 1.3 * trunc


def _div_curl(bank: CurrentBank) -> tuple[float, float]:
    """RMS of finite-difference divergence and curl, in units of sqrt(A) / l^2."""
    h = bank.spacing
    divs, curls = [], []
    for i in range(bank.size):
        cx, cy = bank.node_currents(i).astype(np.float64)

        def d(f: np.ndarray, axis: int) -> np.ndarray:
            return (np.roll(f, -1, axis=axis) - np.roll(f, 1, axis=axis)) / (2 * h)

        divs.append(d(cx, 1) + d(cy, 0))
        curls.append(d(cy, 1) - d(cx, 0))
    scale = math.sqrt(bank.amplitude) / bank.length_scale**2
    return float(np.sqrt(np.mean(np.square(divs)))) / scale, float(
        np.sqrt(np.mean(np.square(curls)))
    ) / scale


def test_stream_currents_are_divergence_free_and_gradient_currents_curl_free() -> None:
    # FD of an exactly solenoidal (irrotational) field leaves (h^2/6)(Dx^3 Dy - Dy^3 Dx):
    # rms (h/l)^2 sqrt(12)/6 ~ 0.036 here; the other operator has rms sqrt(8) ~ 2.8.
    h_over_l = 0.25
    residual = h_over_l**2 * math.sqrt(12) / 6
    div_s, curl_s = _div_curl(small_bank("stream", n=128, size=2))
    div_g, curl_g = _div_curl(small_bank("gradient", n=128, size=2))
    assert div_s < 1.5 * residual and curl_g < 1.5 * residual
    assert 0.5 * math.sqrt(8) < curl_s < 1.5 * math.sqrt(8)
    assert 0.5 * math.sqrt(8) < div_g < 1.5 * math.sqrt(8)


# -- placements and evaluation --------------------------------------------------------------
def test_symmetries_are_the_dihedral_group_of_the_square() -> None:
    mats = [symmetry_matrix(s) for s in range(N_SYMMETRIES)]
    hand = hand_d4()
    assert len({m.tobytes() for m in mats}) == 8
    for m in mats:
        assert any(np.array_equal(m, g) for g in hand)
    assert np.linalg.det(mats[1]) == pytest.approx(1.0)
    np.testing.assert_array_equal(mats[1], [[0, -1], [1, 0]])  # +90 degrees
    assert all(np.linalg.det(mats[s]) == pytest.approx(-1.0) for s in range(4, 8))


@pytest.mark.parametrize("model", ["gradient", "stream"])
def test_episode_current_is_g_transpose_c_of_g_p_plus_s(model: str) -> None:
    bank = small_bank(model, n=64, size=4)
    rng = np.random.default_rng(11)
    x = rng.uniform(-5, 5, 200)
    y = rng.uniform(-5, 5, 200)
    for sym in range(N_SYMMETRIES):
        index, sx, sy = int(rng.integers(4)), *rng.uniform(0, bank.period, 2)
        g = np.array(SYMMETRIES[sym]).reshape(2, 2)
        q = g @ np.stack([x, y]) + np.array([[sx], [sy]])
        nodes = bank.node_currents(index).astype(np.float64)  # [comp, iy, ix]
        coords = np.stack([q[1], q[0]]) / bank.spacing
        c = np.stack(
            [ndimage.map_coordinates(nodes[k], coords, order=1, mode="grid-wrap") for k in (0, 1)]
        )
        expect = g.T @ c
        cx, cy = bank.velocity(
            np.full(200, index), np.full(200, sx), np.full(200, sy), np.full(200, sym), x, y
        )
        scale = bank.rms_speed
        np.testing.assert_allclose(cx, expect[0], rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(cy, expect[1], rtol=0, atol=1e-9 * scale)


def test_batched_and_scalar_paths_give_the_same_numbers() -> None:
    bank = small_bank("stream", n=64, size=5)
    rng = np.random.default_rng(12)
    m = 500
    pl = [bank.draw_placement(rng) for _ in range(m)]
    idx = np.array([p.field for p in pl])
    sx = np.array([p.shift_x for p in pl])
    sy = np.array([p.shift_y for p in pl])
    sym = np.array([p.symmetry for p in pl])
    x = rng.uniform(-20, 20, m)
    y = rng.uniform(-20, 20, m)
    x[:8] = [0.0, -0.0, -1e-300, bank.period, -bank.period, 1e-17, -1e-17, 2 * bank.spacing]
    cx, cy = bank.velocity(idx, sx, sy, sym, x, y)
    ref = np.array(
        [bank.velocity_scalar(*p, float(a), float(b)) for p, a, b in zip(pl, x, y, strict=True)]
    )
    # Same float operations in the same order: equal up to (at most) fused-multiply-add
    # differences between platforms.
    np.testing.assert_allclose(cx, ref[:, 0], rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(cy, ref[:, 1], rtol=1e-13, atol=1e-16)
    assert all(isinstance(v, float) for v in ref[0])
    cx32, cy32 = bank.velocity(idx.astype(np.int32), sx, sy, sym.astype(np.int32), x, y)
    np.testing.assert_array_equal(cx32, cx)
    np.testing.assert_array_equal(cy32, cy)


def test_bilinear_interpolation_is_exact_at_nodes_and_linear_along_edges() -> None:
    bank = small_bank("gradient", n=32, size=2)
    h, n = bank.spacing, bank.n
    nodes = bank.node_currents(1).astype(np.float64)
    ix, iy = np.meshgrid(np.arange(n), np.arange(n))
    cx, cy = bank.placement_velocity(Placement(1, 0.0, 0.0, 0), ix * h, iy * h)
    # ix*h/h may round to just below the node: the weight on the neighbour is then ~1e-16.
    np.testing.assert_allclose(cx, nodes[0], rtol=0, atol=1e-12 * bank.rms_speed)
    np.testing.assert_allclose(cy, nodes[1], rtol=0, atol=1e-12 * bank.rms_speed)
    t = np.linspace(0.0, 1.0, 11)
    for jx, jy in [(3, 5), (n - 1, 7)]:  # the second edge wraps from column n-1 to 0
        cx, cy = bank.placement_velocity(Placement(1, 0.0, 0.0, 0), (jx + t) * h, jy * h)
        a, b = nodes[:, jy, jx], nodes[:, jy, (jx + 1) % n]
        np.testing.assert_allclose(cx, (1 - t) * a[0] + t * b[0], atol=1e-12 * bank.rms_speed)
        np.testing.assert_allclose(cy, (1 - t) * a[1] + t * b[1], atol=1e-12 * bank.rms_speed)


def test_velocity_is_periodic_with_the_torus_side() -> None:
    bank = small_bank("gradient", n=32, size=2)
    rng = np.random.default_rng(13)
    p = Placement(1, 0.3, 0.1, 6)
    x, y = rng.uniform(-1, 1, 50), rng.uniform(-1, 1, 50)
    a = bank.placement_velocity(p, x, y)
    b = bank.placement_velocity(p, x + bank.period, y - 2 * bank.period)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * bank.rms_speed)


@pytest.mark.parametrize("model", ["gradient", "stream"])
def test_grid_potential_is_consistent_with_grid_velocity_for_every_symmetry(model: str) -> None:
    bank = small_bank(model, n=64, size=2)
    h = bank.spacing
    xs = h * np.arange(-20, 21)
    ys = h * np.arange(-15, 16)
    for sym in range(N_SYMMETRIES):
        shift = (7 * h, 50 * h)  # node-aligned: the potential is exact at the nodes
        pot = bank.grid_potential(1, shift, sym, xs, ys)
        cx, cy = bank.grid_velocity(1, shift, sym, xs, ys)
        assert pot.shape == cx.shape == (len(ys), len(xs))
        dpx = (pot[1:-1, 2:] - pot[1:-1, :-2]) / (2 * h)
        dpy = (pot[2:, 1:-1] - pot[:-2, 1:-1]) / (2 * h)
        ex, ey = (dpx, dpy) if model == "gradient" else (dpy, -dpx)
        err = np.sqrt(np.mean((ex - cx[1:-1, 1:-1]) ** 2 + (ey - cy[1:-1, 1:-1]) ** 2))
        assert err < 0.15 * bank.rms_speed, (sym, err)


def test_draw_placement_uses_exactly_four_uniforms() -> None:
    bank = small_bank("gradient", n=32, size=5)
    r1, r2 = np.random.default_rng(21), np.random.default_rng(21)
    p = bank.draw_placement(r1)
    u = r2.random(PLACEMENT_DRAWS)
    assert p == (int(u[0] * 5), u[1] * bank.period, u[2] * bank.period, int(u[3] * 8))
    assert r1.random() == r2.random()
    draws = [bank.draw_placement(r1) for _ in range(2000)]
    assert {d.field for d in draws} == set(range(5))
    assert {d.symmetry for d in draws} == set(range(8))
    assert all(0 <= d.shift_x < bank.period and 0 <= d.shift_y < bank.period for d in draws)


# -- the bank: construction, determinism, cache ---------------------------------------------
def test_bank_is_deterministic_by_seed_and_fields_do_not_depend_on_bank_size() -> None:
    a = small_bank("gradient", n=32, size=3, seed=5)
    b = small_bank("gradient", n=32, size=5, seed=5)
    c = small_bank("gradient", n=32, size=3, seed=6)
    for i in range(3):
        np.testing.assert_array_equal(a.node_currents(i), b.node_currents(i))
        np.testing.assert_array_equal(a.potential(i), b.potential(i))
        assert not np.allclose(a.node_currents(i), c.node_currents(i))


def test_from_config_shares_one_bank_per_current_settings() -> None:
    clear_bank_cache()
    cfg = AUVConfig(current_model="gradient", current_grid_size=32, current_bank_size=2)
    a = CurrentBank.from_config(cfg)
    assert a is CurrentBank.from_config(cfg.replace(sigma=0.25, dt=0.01))
    assert a is not CurrentBank.from_config(cfg.replace(current_bank_seed=1))
    assert CurrentBank.from_config(cfg.replace(current_model="none")) is None
    assert CurrentBank.from_config(cfg.replace(current_strength=0.0)) is None
    assert a is not None and a.nbytes == 2 * 33 * 33 * 8
    with pytest.raises(ValueError, match="current_grid_spacing"):
        CurrentBank.from_config(cfg.replace(current_grid_spacing=0.06))


def test_default_bank_memory_is_shared_not_per_environment() -> None:
    cfg = AUVConfig(current_model="stream")
    bank = CurrentBank.from_config(cfg)
    assert bank is not None and bank.size == 16 and bank.n == 512
    assert bank.nbytes < 35 * 2**20


def test_bank_rejects_bad_input() -> None:
    bank = small_bank("gradient", n=32, size=3)
    one = np.zeros(4, dtype=np.int64)
    f = np.zeros(4)
    with pytest.raises(ValueError, match="symmetry"):
        bank.velocity(one, f, f, one + 8, f, f)
    with pytest.raises(ValueError, match="symmetry"):
        bank.velocity(one, f, f, one - 1, f, f)
    with pytest.raises(ValueError, match="index"):
        bank.velocity(one + 3, f, f, one, f, f)
    with pytest.raises(ValueError, match="index"):
        bank.velocity(one.astype(np.int32) - 1, f, f, one, f, f)
    with pytest.raises(ValueError, match="index"):
        bank.velocity(f, f, f, one, f, f)
    with pytest.raises(ValueError, match="x"):
        bank.velocity(one, f, f, one, np.zeros(5), f)
    with pytest.raises(ValueError, match="1-D"):
        bank.velocity(*(a.reshape(2, 2) for a in (one, f, f, one, f, f)))
    with pytest.raises(ValueError, match="shift_x"):
        bank.velocity(one, [0.0] * 4, f, one, f, f)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="symmetry"):
        bank.velocity_scalar(0, 0.0, 0.0, 8, 0.0, 0.0)
    with pytest.raises(ValueError, match="index"):
        bank.velocity_scalar(3, 0.0, 0.0, 0, 0.0, 0.0)
    with pytest.raises(ValueError, match="index"):
        bank.node_currents(-1)
    with pytest.raises(ValueError, match="symmetry"):
        symmetry_matrix(8)
    with pytest.raises(ValueError, match="model"):
        CurrentBank("curl", n=16, spacing=0.025, amplitude=1.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="rng"):
        bank.draw_placement(np.random.RandomState(0))  # type: ignore[arg-type]


@pytest.mark.parametrize("model", ["gradient", "stream"])
def test_bank_fields_are_the_samplers_gradients_for_each_pairs_seed(model: str) -> None:
    """Field i is pair i // 2 of ``default_rng(SeedSequence(seed).spawn(pairs)[i // 2])``:
    its node currents are the sampler's gradient (rotated for the stream model) for that
    generator, and its potential the sampler's Phi."""
    seed, size, amp = 3, 5, 0.5 * (0.06 * 0.1) ** 2
    bank = small_bank(model, n=32, size=size, seed=seed, amplitude=amp)
    children = np.random.SeedSequence(seed).spawn((size + 1) // 2)
    for i in range(size):
        rng = np.random.default_rng(children[i // 2])
        phi, gx, gy = sample_periodic_gp_with_gradient(32, 0.025, amp, 0.1, rng, n_fields=2)
        cx, cy = (gx[i % 2], gy[i % 2]) if model == "gradient" else (gy[i % 2], -gx[i % 2])
        nodes = bank.node_currents(i)
        np.testing.assert_array_equal(nodes[0], cx.astype(np.float32))
        np.testing.assert_array_equal(nodes[1], cy.astype(np.float32))
        np.testing.assert_array_equal(bank.potential(i), phi[i % 2])
    # the regenerated potential is cached, read-only inside, a fresh copy outside
    p = bank.potential(0)
    p[:] = 0.0
    assert bank.potential(0).any()


def test_torus_narrower_than_a_length_scale_is_refused() -> None:
    with pytest.raises(ValueError, match="torus side"):
        CurrentBank("gradient", n=4, spacing=0.02, amplitude=1.0, length_scale=0.1)
    cfg = AUVConfig(current_model="gradient", current_grid_size=8, current_grid_spacing=0.01)
    with pytest.raises(ValueError, match="current_grid_size \\* current_grid_spacing"):
        CurrentBank.from_config(cfg)
