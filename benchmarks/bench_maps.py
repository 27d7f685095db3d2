"""Timings of the parametric maps: vectorised CEA, batched transients vs scipy RK23, chunked runner, Dask.

Run from a checkout: ``python benchmarks/bench_maps.py [--quick]``. Prints one line per measurement
and the ratios; docs/performance.md ("Parametric maps") records them. Wall-clock best of a few
repeats with ``time.perf_counter``; the machine may be shared, so compare ratios, not absolutes.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np

from modaltool.squeal.model import TEOH2013, state_matrix, system_matrices
from modaltool.squeal.runner import run_chunked
from modaltool.squeal.sweep import COP_THETA_DEG, cop_map, stability_fields


def best_of(func, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        func()
        times.append(time.perf_counter() - t)
    return min(times)


def bench_cea(repeat: int) -> float:
    cop_map(TEOH2013, 0.5)  # warm-up (imports, LAPACK)
    vectorised = best_of(lambda: cop_map(TEOH2013, 0.5), repeat)
    a = TEOH2013.arrays()
    sample = [(t1, t2) for t1 in COP_THETA_DEG[::10] for t2 in COP_THETA_DEG[::10]]

    def loop():
        for t1, t2 in sample:
            np.linalg.eigvals(state_matrix(*system_matrices(**{**a, "theta1": np.deg2rad(t1), "theta2": np.deg2rad(t2)}, mu=0.5)))

    per_point = best_of(loop, repeat) / len(sample)
    n = COP_THETA_DEG.size**2
    print(f"CEA cop map 111 x 111 ({n} points), vectorised:      {vectorised * 1e3:8.1f} ms  (target < 1000 ms)")
    print(f"CEA one point at a time (Python loop), estimated:    {per_point * n * 1e3:8.1f} ms  -> {per_point * n / vectorised:5.1f}x")
    return vectorised


def bench_runner(repeat: int, workers: int) -> None:
    t1, t2 = (g.ravel() for g in np.meshgrid(COP_THETA_DEG, COP_THETA_DEG, indexing="ij"))
    points, options = {"theta1_deg": t1, "theta2_deg": t2}, {"fixed": {"mu": 0.5}}
    chunked = best_of(lambda: run_chunked(stability_fields, TEOH2013, points, options, chunk_size=2048), repeat)
    print(f"CEA cop map through the chunked runner (2048/chunk): {chunked * 1e3:8.1f} ms")
    with tempfile.TemporaryDirectory() as store:
        run_chunked(stability_fields, TEOH2013, points, options, chunk_size=2048, store=store)
        resumed = best_of(lambda: run_chunked(stability_fields, TEOH2013, points, options, chunk_size=2048, store=store), repeat)
    print(f"  ... re-run, every chunk reused from the store:     {resumed * 1e3:8.1f} ms")
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        print("dask.distributed not installed: local-cluster timing skipped")
        return
    t = time.perf_counter()
    run_chunked(stability_fields, TEOH2013, points, options, chunk_size=2048, workers=workers)
    print(f"  ... on a new LocalCluster of {workers} processes (incl. start-up): {(time.perf_counter() - t) * 1e3:8.1f} ms")


def bench_transient(n_points: int, duration_s: float, n_rk: int) -> None:
    """Batched fast integrator (what transient maps use) vs one scipy RK23 call per point, same points."""
    from modaltool.squeal.transient import simulate, simulate_batch

    rng = np.random.default_rng(0)
    t1, t2 = rng.uniform(35, 145, n_points), rng.uniform(35, 145, n_points)
    simulate_batch(TEOH2013, {"mu": np.array([0.5])}, duration_s=0.001)  # warm-up
    t = time.perf_counter()
    simulate_batch(TEOH2013, {"theta1_deg": t1, "theta2_deg": t2, "mu": 0.5}, duration_s=duration_s, chunk_size=512)
    batched = (time.perf_counter() - t) / n_points
    t = time.perf_counter()
    for i in range(n_rk):
        simulate(TEOH2013.with_values(theta1_deg=float(t1[i]), theta2_deg=float(t2[i])), 0.5, duration_s=duration_s, method="rk23")
    rk23 = (time.perf_counter() - t) / n_rk
    print(f"transient {duration_s * 1e3:g} ms, batched fast path ({n_points} points): {batched * 1e3:8.2f} ms/point")
    print(f"transient {duration_s * 1e3:g} ms, scipy RK23 ({n_rk} of the same points):  {rk23 * 1e3:8.2f} ms/point -> {rk23 / batched:6.0f}x (target >= 100x)")
    print(f"  estimated 111 x 111 transient map: batched {batched * 12321:7.1f} s, RK23 {rk23 * 12321 / 3600:6.1f} h")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats, shorter transients")
    parser.add_argument("--workers", type=int, default=2, help="processes of the local Dask cluster")
    args = parser.parse_args()
    repeat = 2 if args.quick else 5
    print(f"modaltool map benchmarks ({os.cpu_count()} CPUs, OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')})")
    bench_cea(repeat)
    bench_runner(repeat, args.workers)
    bench_transient(128 if args.quick else 512, 0.01, 3 if args.quick else 6)


if __name__ == "__main__":
    main()
