"""Modal-fit benchmark: modaltool (pLSCF + stabilization + selection + LSFD) vs sdypy-EMA vs SDynPy.

One synthetic data set in memory (default: 120 response DOFs, 3 references, 8192 lines, 20 modes
with a close pair, 1 % noise); each library runs its stabilization up to order 100, selection
and LSFD on identical data; wall time and accuracy against the true modes are printed side by
side. Not a test (pytest does not collect benchmarks/).

* modaltool: :func:`modaltool.ident.engines.fit_modes` with automatic selection.
* sdypy-EMA: single reference, so run per reference column (LSCF, ``select_closest_poles`` with
  the true frequencies as guesses, which favours it, then ``get_constants``); each mode is taken
  from the column with the largest modal constants for it. Its fastest configuration: one BLAS
  thread (threadpoolctl), 10-15x faster than two threads on this machine.
* SDynPy PolyPy: when importable (``pip install sdynpy`` into the benchmark's environment,
  ``QT_QPA_PLATFORM=offscreen``): polynomial orders 2..N, the stable poles closest to the true
  frequencies, ``compute_shapes``; skipped with a note otherwise.

Each library runs ``--repeat`` times (default 3) on the same data; the fastest run is reported
(the ``timeit`` convention: the others measure the machine, not the code) and its accuracy.

Usage: ``python benchmarks/bench_fit.py [--quick] [--order N] [--repeat N] [--skip-sdypy]``
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import time
import warnings

import numpy as np

from modaltool.frf import DOF, FRFSet, FRFType
from modaltool.ident.engines import FitOptions, fit_modes
from modaltool.mac import mac
from modaltool.modes import modal_from_poles, poles_from_modal
from modaltool.synth import residues_from_real_modes, synthesize


def dataset(n_dofs: int, n_refs: int, n_lines: int, n_modes: int, noise: float, seed: int = 1):
    """Accelerance FRFs of random real modes on 0.5 Hz lines, with a close pair (0.4 % apart)."""
    rng = np.random.default_rng(seed)
    step = 0.5
    freq = np.arange(n_lines) * step
    top = freq[-1]
    fn = np.sort(np.linspace(0.06, 0.92, n_modes) * top * (1 + rng.uniform(-0.01, 0.01, n_modes)))
    pair = n_modes // 2
    fn[pair] = fn[pair - 1] * 1.004  # close pair: 0.4 % apart, overlapping at these dampings
    zeta = rng.uniform(0.005, 0.02, n_modes)
    shapes = rng.standard_normal((n_dofs, n_modes)) * 0.3
    refs = np.linspace(0, n_dofs - 1, n_refs + 2)[1:-1].astype(int)
    poles = poles_from_modal(fn, zeta)
    residues = residues_from_real_modes(shapes, shapes[refs], poles)
    frf = synthesize(
        freq, poles, residues,
        [DOF(i + 1, 3) for i in range(n_dofs)], [DOF(int(r) + 1, 3) for r in refs],
        frf_type=FRFType.ACCELERANCE, noise=noise, seed=seed,
    )
    band = (0.03 * top, 0.96 * top)
    return frf, fn, zeta, shapes, band


def accuracy(fn, zeta, shapes, got_fn, got_zeta, got_shapes):
    """Max frequency error (%), max damping error (% of value), min MAC, modes missed."""
    if got_fn.size == 0:
        return np.nan, np.nan, np.nan, fn.size
    nearest = np.array([int(np.argmin(np.abs(got_fn - f))) for f in fn])
    ok = np.abs(got_fn[nearest] / fn - 1) < 0.01
    missed = int((~ok).sum()) + (fn.size - len(set(nearest[ok].tolist())) - int((~ok).sum()))
    k = nearest[ok]
    ferr = 100 * np.max(np.abs(got_fn[k] / fn[ok] - 1))
    zerr = 100 * np.max(np.abs(got_zeta[k] / zeta[ok] - 1))
    m = np.diag(mac(got_shapes[:, k], shapes[:, ok])).min()
    return ferr, zerr, m, missed


def run_modaltool(frf: FRFSet, band, order: int):
    t0, c0 = time.perf_counter(), time.process_time()
    result = fit_modes(frf, FitOptions(band_hz=band, max_order=order))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    m = result.modal_model
    return (wall, cpu), m.natural_frequencies_hz, m.damping_ratios, m.mode_shapes, result.timings_s


def run_sdypy(frf: FRFSet, band, order: int, targets):
    from sdypy import EMA
    from threadpoolctl import threadpool_limits

    f = frf.frequency_hz
    lower = max(band[0], f[1])
    per_column = []
    t0, c0 = time.perf_counter(), time.process_time()
    with threadpool_limits(limits=1, user_api="blas"), warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()):
        warnings.simplefilter("ignore")
        for j in range(frf.n_references):
            model = EMA.Model(frf=np.array(frf.frf[:, j, :]), freq=np.array(f), lower=lower, upper=band[1],
                              pol_order_high=order, frf_form="accelerance")
            model.get_poles(method="lscf", show_progress=False)
            model.select_closest_poles(list(targets))
            poles = np.array([model.all_poles[a][b] for a, b in np.asarray(model.pole_ind, int)])
            if np.all(np.isfinite(poles)) and np.all(np.abs(poles) > 0):
                model.get_constants(f_lower=lower, f_upper=band[1])
                per_column.append((poles, np.asarray(model.A)))
            else:
                per_column.append((poles, None))
    wall = (time.perf_counter() - t0, time.process_time() - c0)
    usable = [(p, a) for p, a in per_column if a is not None]
    if not usable:
        return wall, np.array([]), np.array([]), np.zeros((frf.n_outputs, 0)), len(per_column)
    strength = np.array([np.linalg.norm(a, axis=0) for _, a in usable])  # (columns, modes)
    best = np.argmax(strength, axis=0)
    poles = np.array([usable[c][0][r] for r, c in enumerate(best)])
    shapes = np.column_stack([usable[c][1][:, r] for r, c in enumerate(best)])
    fn, zeta = modal_from_poles(np.where(poles.imag < 0, poles.conj(), poles))
    return wall, fn, zeta, shapes, len(per_column) - len(usable)


def run_sdynpy(frf: FRFSet, band, order: int, targets):
    """SDynPy PolyPy: poles for polynomial orders 2..order, then, as for sdypy-EMA, the fully stable
    pole of the highest order closest to each true frequency (SDynPy has no automatic picker),
    then its multi-reference LSFD (``compute_shapes``). One BLAS thread."""
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    try:
        import sdynpy as sdpy
    except ImportError:
        return None
    from threadpoolctl import threadpool_limits

    resp = sdpy.coordinate_array(node=[d.node for d in frf.response_dofs], direction=3)
    ref = sdpy.coordinate_array(node=[d.node for d in frf.reference_dofs], direction=3)
    data = sdpy.data_array(sdpy.data.FunctionTypes.FREQUENCY_RESPONSE_FUNCTION, np.array(frf.frequency_hz),
                           np.array(frf.frf), sdpy.coordinate.outer_product(resp, ref))
    t0, c0 = time.perf_counter(), time.process_time()
    with threadpool_limits(limits=1, user_api="blas"), contextlib.redirect_stdout(io.StringIO()):
        polypy = sdpy.PolyPy(data, band[0], band[1], displacement_derivative=2)
        polypy.compute_poles(np.arange(2, order + 1))
        top = polypy.pole_list[0]  # highest order first
        stable = np.flatnonzero(top["freq_stable"] & top["damp_stable"] & top["part_stable"])
        pick = [int(stable[np.argmin(np.abs(top["omega"][stable] / (2 * np.pi) - f))]) for f in targets]
        polypy.compute_shapes(top[pick])
    wall = (time.perf_counter() - t0, time.process_time() - c0)
    shapes = np.asarray(polypy.shapes.shape_matrix).T  # (n_dofs, n_modes), nodes in response order
    return wall, top["omega"][pick] / (2 * np.pi), top["zeta"][pick], shapes


def fastest(repeat: int, run, *args):
    """The result of the fastest of ``repeat`` calls of ``run(*args)`` (wall time first), or None."""
    best = None
    for _ in range(max(1, repeat)):
        out = run(*args)
        if out is None:
            return None
        if best is None or out[0][0] < best[0][0]:
            best = out
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="40 DOFs, 2 references, 4096 lines, 10 modes, order 60")
    parser.add_argument("--order", type=int, help="highest model order (default 100, 60 with --quick)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per library, the fastest is reported (default 3)")
    parser.add_argument("--skip-sdypy", action="store_true", help="modaltool only")
    args = parser.parse_args()
    size = (40, 2, 4096, 10) if args.quick else (120, 3, 8192, 20)
    order = args.order or (60 if args.quick else 100)
    frf, fn, zeta, shapes, band = dataset(*size, noise=0.01)
    print(f"data: {size[0]} outputs x {size[1]} references x {size[2]} lines, {size[3]} modes "
          f"(close pair {fn[size[3] // 2 - 1]:.1f}/{fn[size[3] // 2]:.1f} Hz), 1 % noise, "
          f"band {band[0]:.0f}-{band[1]:.0f} Hz, max order {order}")
    rows = []
    wall, gf, gz, gs, steps = fastest(args.repeat, run_modaltool, frf, band, order)
    rows.append(("modaltool", wall, *accuracy(fn, zeta, shapes, gf, gz, gs), ", ".join(f"{k} {v:.2f}s" for k, v in steps.items())))
    if not args.skip_sdypy:
        wall, gf, gz, gs, failed = fastest(args.repeat, run_sdypy, frf, band, order, fn)
        rows.append(("sdypy-EMA", wall, *accuracy(fn, zeta, shapes, gf, gz, gs), f"1 BLAS thread, {size[1]} columns, {failed} failed"))
    sdynpy = fastest(args.repeat, run_sdynpy, frf, band, order, fn)
    if sdynpy is not None:
        wall, gf, gz, gs = sdynpy
        rows.append(("SDynPy", wall, *accuracy(fn, zeta, shapes, gf, gz, gs), "PolyPy, 1 BLAS thread, true frequencies as guesses"))
    print()
    print(f"fastest of {args.repeat} runs each")
    print(f"{'library':<11} {'wall s':>8} {'ratio':>7} {'CPU s':>8} {'ratio':>7} {'max df %':>9} {'max dz %':>9} {'min MAC':>8} {'missed':>6}  notes")
    base_wall, base_cpu = rows[0][1]
    for name, (wall, cpu), ferr, zerr, m, missed, notes in rows:
        print(f"{name:<11} {wall:>8.2f} {wall / base_wall:>6.1f}x {cpu:>8.2f} {cpu / base_cpu:>6.1f}x "
              f"{ferr:>9.4f} {zerr:>9.3f} {m:>8.5f} {missed:>6}  {notes}")
    if sdynpy is None:
        print("SDynPy PolyPy: skipped, not importable here (pip install sdynpy into a separate benchmark venv)")


if __name__ == "__main__":
    main()
