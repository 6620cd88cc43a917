"""Speed of the GP current model, each figure beside a trivial baseline from the same run.

    python scripts/bench_currents.py [--n 512] [--num-points 1024] [--out reports/bench_currents.json]

- sampling: one exact ``n x n`` pair (``sample_periodic_gp``), a pair with its gradient,
  and the default 16-field :class:`auv_gym.currents.CurrentBank`, in seconds;
- batched evaluation: ``CurrentBank.velocity`` at ``--num-points`` points (each with its
  own placement, as in the vector env), per call and per point, against ``np.cos`` on an
  array of the same length;
- scalar evaluation: ``CurrentBank.velocity_scalar`` per call against ``math.cos``
  wrapped in a Python function call.

Times are the best of several repeats (the least disturbed by other processes). Pin to one
core with ``taskset -c 0`` for the "one core" figure.
"""

from __future__ import annotations

import argparse
import math
import time
import timeit
from collections.abc import Callable
from pathlib import Path

import numpy as np

from auv_gym.config import AUVConfig
from auv_gym.currents import CurrentBank, sample_periodic_gp, sample_periodic_gp_with_gradient
from auv_gym.io import write_json_atomic


def best_seconds(fn: Callable[[], object], number: int, repeat: int = 7) -> float:
    """Best per-call time of ``fn`` over ``repeat`` runs of ``number`` calls."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def once(fn: Callable[[], object], repeat: int = 3) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--n", type=int, default=512, help="grid size for the sampling figures")
    p.add_argument("--num-points", type=int, default=1024, help="batch size for velocity()")
    p.add_argument("--model", choices=("gradient", "stream"), default="gradient")
    p.add_argument("--out", type=Path, default=Path("reports/bench_currents.json"))
    a = p.parse_args()
    cfg = AUVConfig(current_model=a.model, current_grid_size=a.n)
    amp, ell, h = cfg.current_amplitude, cfg.current_length_scale, cfg.current_grid_spacing
    rng = np.random.default_rng(0)
    res: dict[str, object] = {"n": a.n, "num_points": a.num_points, "model": a.model}

    print(f"[1/3] sampling on {a.n}x{a.n}", flush=True)
    res["sample_pair_s"] = once(lambda: sample_periodic_gp(a.n, h, amp, ell, rng, n_fields=2))
    res["sample_pair_with_gradient_s"] = once(
        lambda: sample_periodic_gp_with_gradient(a.n, h, amp, ell, rng, n_fields=2)
    )
    res["bank_build_s"] = once(
        lambda: CurrentBank(
            a.model, n=a.n, spacing=h, amplitude=amp, length_scale=ell, size=cfg.current_bank_size
        ),
        repeat=1,
    )
    bank = CurrentBank.from_config(cfg)
    assert bank is not None
    res["bank_mib"] = bank.nbytes / 2**20
    print(
        f"      pair {res['sample_pair_s']:.4f} s, pair+gradient "
        f"{res['sample_pair_with_gradient_s']:.4f} s, bank of {bank.size} "
        f"{res['bank_build_s']:.3f} s ({res['bank_mib']:.1f} MiB)",
        flush=True,
    )

    print(f"[2/3] batched velocity at N = {a.num_points}", flush=True)
    m = a.num_points
    pl = [bank.draw_placement(rng) for _ in range(m)]
    idx = np.array([q.field for q in pl], dtype=np.int64)
    sx = np.array([q.shift_x for q in pl])
    sy = np.array([q.shift_y for q in pl])
    sym = np.array([q.symmetry for q in pl], dtype=np.int64)
    x = rng.uniform(-5.0, 5.0, m)
    y = rng.uniform(-5.0, 5.0, m)
    number = max(1, 200_000 // m)
    t_vel = best_seconds(lambda: bank.velocity(idx, sx, sy, sym, x, y), number)
    t_vel_nc = best_seconds(lambda: bank.velocity(idx, sx, sy, sym, x, y, check=False), number)
    t_cos = best_seconds(lambda: np.cos(x), number)
    res.update(
        velocity_us=t_vel * 1e6,
        velocity_unchecked_us=t_vel_nc * 1e6,
        velocity_ns_per_point=t_vel / m * 1e9,
        np_cos_us=t_cos * 1e6,
        velocity_over_np_cos=t_vel / t_cos,
    )
    print(
        f"      velocity {t_vel * 1e6:.1f} us ({t_vel / m * 1e9:.1f} ns/point; "
        f"check=False {t_vel_nc * 1e6:.1f} us), np.cos {t_cos * 1e6:.1f} us, "
        f"ratio {t_vel / t_cos:.1f}",
        flush=True,
    )

    print("[3/3] scalar velocity", flush=True)
    p0 = pl[0]
    xs, ys = float(x[0]), float(y[0])

    def py_cos() -> float:
        return math.cos(xs)

    t_sc = best_seconds(lambda: bank.velocity_scalar(*p0, xs, ys), 100_000)
    t_pc = best_seconds(py_cos, 100_000)
    res.update(
        velocity_scalar_us=t_sc * 1e6,
        python_cos_call_us=t_pc * 1e6,
        velocity_scalar_over_cos_call=t_sc / t_pc,
    )
    print(
        f"      velocity_scalar {t_sc * 1e6:.2f} us, Python call of math.cos "
        f"{t_pc * 1e6:.3f} us, ratio {t_sc / t_pc:.1f}",
        flush=True,
    )
    write_json_atomic(a.out, res)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
