"""Benchmark: the 111 x 111 theta1 x theta2 map of 0.05 s transients, fast path vs scipy RK23 per point.

RK23 is timed on a few points of the map and extrapolated to the 12321 points; the fast path is
timed on ``--points`` points of the map (one chunk) and extrapolated, or on the whole map with
``--full``. The verdicts of the RK23 points are compared with the fast path's. Not run by pytest::

    python benchmarks/bench_transient.py [--rk23-points 3] [--points 2048] [--full] [--mu 0.5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from modaltool.squeal.model import TEOH2013
from modaltool.squeal.transient import limit_cycle, simulate, transient_summary, dominant_frequency

N_SIDE = 111


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rk23-points", type=int, default=3, help="map points integrated with RK23 (count)")
    parser.add_argument("--points", type=int, default=2048, help="map points timed on the fast path (count)")
    parser.add_argument("--full", action="store_true", help="time the fast path on the whole 111 x 111 map")
    parser.add_argument("--mu", type=float, default=0.5, help="friction coefficient (-)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sampled RK23 points")
    args = parser.parse_args()

    theta = np.linspace(35.0, 145.0, N_SIDE)
    t1, t2 = (a.ravel() for a in np.meshgrid(theta, theta, indexing="ij"))
    n_map = t1.size
    rng = np.random.default_rng(args.seed)
    # The preset point (35, 115) first: the reference limit cycle; then random map points.
    sample = np.concatenate([[np.argmin(np.hypot(t1 - 35.0, t2 - 115.0))], rng.choice(n_map, args.rk23_points - 1, replace=False)])

    rk_time, rk_verdicts = [], []
    for k in sample:
        params = TEOH2013.with_values(theta1_deg=float(t1[k]), theta2_deg=float(t2[k]))
        start = time.perf_counter()
        r = simulate(params, args.mu, method="rk23")
        rk_time.append(time.perf_counter() - start)
        c = limit_cycle(r)
        rk_verdicts.append(c.verdict)
        print(f"RK23  theta=({t1[k]:.0f}, {t2[k]:.0f}) deg: {rk_time[-1]:6.1f} s  {c.verdict:16s} amplitude {c.amplitude_m:.4e} m  "
              f"f {dominant_frequency(r)[1]:.1f} Hz")
    rk_per_point = float(np.mean(rk_time))
    print(f"RK23: {rk_per_point:.2f} s per point -> {rk_per_point * n_map / 3600:.1f} h for the {N_SIDE} x {N_SIDE} map (extrapolated)")

    check = transient_summary(TEOH2013, {"theta1_deg": t1[sample], "theta2_deg": t2[sample], "mu": args.mu})
    for k, v_rk, v_fast, a in zip(sample, rk_verdicts, check.limit_cycle.verdict, check.limit_cycle.amplitude_m):
        print(f"fast  theta=({t1[k]:.0f}, {t2[k]:.0f}) deg: {v_fast:16s} amplitude {a:.4e} m  (RK23: {v_rk})")
    print(f"verdicts agree on {sum(a == b for a, b in zip(rk_verdicts, check.limit_cycle.verdict))}/{len(sample)} points")

    idx = np.arange(n_map) if args.full else rng.choice(n_map, min(args.points, n_map), replace=False)
    start = time.perf_counter()
    summary = transient_summary(TEOH2013, {"theta1_deg": t1[idx], "theta2_deg": t2[idx], "mu": args.mu}, chunk_size=1024)
    fast = time.perf_counter() - start
    fast_map = fast * n_map / idx.size
    counts = {v: int(np.sum(summary.limit_cycle.verdict == v)) for v in ("decays", "limit cycle", "grows unbounded")}
    print(f"fast: {fast:.1f} s for {idx.size} points -> {fast_map:.1f} s for the map ({fast_map / n_map * 1e3:.2f} ms per point); verdicts {counts}")
    print(f"speed-up over RK23 per point (sample mean): {rk_per_point * n_map / fast_map:.0f}x")
    # RK23's cost depends on the verdict (a decaying run has no switch; a limit cycle switches
    # every cycle): weight its time per verdict by the map's verdict counts. A verdict RK23 was not
    # timed on gets the cheapest sampled time (a lower bound of RK23's cost, so of the ratio).
    per_verdict = {v: np.mean([t for t, w in zip(rk_time, rk_verdicts) if w == v]) for v in set(rk_verdicts)}
    weighted = sum(per_verdict.get(v, min(rk_time)) * c for v, c in counts.items()) * n_map / idx.size
    print(f"RK23 weighted by verdict: {weighted / 3600:.1f} h for the map -> speed-up {weighted / fast_map:.0f}x")


if __name__ == "__main__":
    main()
