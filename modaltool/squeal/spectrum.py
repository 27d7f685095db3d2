"""Limit-cycle metrics and spectrum peak of squeal-model transients (single runs or batches).

Both functions take a :class:`~modaltool.squeal.transient.TransientResult` (any object with
``time_s`` and ``x_m, y_m`` of shape (..., n_t)) and work over the leading batch axes.

Envelope: the run is cut into :data:`N_WINDOWS` windows (2.5 ms, about five cycles, for 0.05 s);
the envelope of a window is the largest displacement ``hypot(x, y)`` about the static equilibrium
in it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import DimensionError, ParameterError
from .model import belt_thresholds

#: A run whose friction still reverses in its last quarter and whose envelope changes there by
#: less than this rate (1/s: under 22 % over the last 12.5 ms of a 50 ms run) is a limit cycle
#: kept up by the reversals, even when it settled below the start-up transient (low belt speed).
SETTLED_RATE_PER_S = 20.0
#: Number of envelope windows a run is cut into.
N_WINDOWS = 20
#: A run is bounded (saturated) when the envelope rate over its last quarter is below this
#: fraction of its initial growth rate.
SATURATION_FRACTION = 0.1


@dataclass(frozen=True)
class LimitCycle:
    """What a transient grows into; fields are scalars for one run, arrays of shape (...) for a batch.

    Attributes
    ----------
    growth_rate_per_s : float or ndarray, 1/s
        Exponential rate of the envelope, least-squares fit of ``log(envelope)`` from the start to
        the first window reaching half the largest envelope (the whole run when it never grows);
        compare with the CEA real part ``Re(lambda)``.
    amplitude_m : float or ndarray, m
        Mean envelope of the last two windows (the last cycles), displacement about equilibrium.
    grows : bool or ndarray of bool
        The run does not die out: its last cycles are larger than the first window (after the
        preload step), or the friction reversals keep it going at a steady amplitude below the
        start-up transient (see :data:`SETTLED_RATE_PER_S`; the low-belt-speed limit cycle).
    bounded : bool or ndarray of bool
        The amplitude stops growing: the envelope rate over the last quarter of the run is below
        ``SATURATION_FRACTION`` of the growth rate (always true for a decaying run; false for a
        run stopped at ``max_amplitude_m``).
    verdict : str or ndarray of str
        ``"decays"``, ``"limit cycle"`` (grows and bounded) or ``"grows unbounded"``.
    """

    growth_rate_per_s: Any
    amplitude_m: Any
    grows: Any
    bounded: Any
    verdict: Any


def envelope(result: Any, n_windows: int = N_WINDOWS) -> tuple[np.ndarray, np.ndarray]:
    """Window envelope of the displacement about equilibrium.

    Returns
    -------
    time_s : ndarray of float, shape (n_windows,), s (window centres)
    envelope_m : ndarray of float, shape (..., n_windows), m
    """
    t, x, y = _series(result)
    n_t = t.size
    if n_t < 2 * n_windows:
        raise ParameterError(f"{n_t} samples are too few for {n_windows} envelope windows; need >= {2 * n_windows}")
    edges = np.linspace(0, n_t, n_windows + 1).astype(int)
    r = np.hypot(x, y)
    env = np.stack([r[..., a:b].max(axis=-1) for a, b in zip(edges[:-1], edges[1:])], axis=-1)
    centres = np.array([t[a:b].mean() for a, b in zip(edges[:-1], edges[1:])])
    return centres, env


def limit_cycle(result: Any) -> LimitCycle:
    """Growth rate, last-cycles amplitude and verdict of a transient (batched over leading axes).

    Parameters
    ----------
    result : TransientResult
        Series of shape (..., n_t); runs stopped at ``max_amplitude_m`` (``stopped_s`` finite)
        are "grows unbounded".

    Returns
    -------
    LimitCycle
    """
    tc, env = envelope(result)
    if np.any(env <= 0):
        raise ParameterError("a run does not move (zero envelope): nothing excites it; give an initial state off equilibrium")
    log_env = np.log(env)
    peak = env.max(axis=-1, keepdims=True)
    # First window at half the largest envelope: the fit stops there, before saturation.
    k_half = np.argmax(env >= 0.5 * peak, axis=-1)
    n_fit = np.where(k_half >= 2, k_half + 1, env.shape[-1])
    use = np.arange(env.shape[-1]) < n_fit[..., None]
    growth = _slope(tc, log_env, use)
    last_quarter = np.arange(env.shape[-1]) >= env.shape[-1] * 3 // 4
    late = _slope(tc, log_env, np.broadcast_to(last_quarter, env.shape))
    amplitude = env[..., -2:].mean(axis=-1)
    stopped = np.isfinite(np.asarray(getattr(result, "stopped_s", np.inf)))
    sustained = ~stopped & _friction_reverses_late(result) & (late > -SETTLED_RATE_PER_S)
    grows = (amplitude > env[..., 0]) | stopped | sustained
    bounded = ~stopped & (~grows | sustained | (late < SATURATION_FRACTION * np.abs(growth)))
    verdict = np.where(~grows, "decays", np.where(bounded, "limit cycle", "grows unbounded"))
    if verdict.ndim == 0:
        return LimitCycle(float(growth), float(amplitude), bool(grows), bool(bounded), str(verdict))
    return LimitCycle(growth, amplitude, grows, bounded, verdict.astype(object))


def _friction_reverses_late(result: Any) -> np.ndarray:
    """Whether a drum velocity exceeds a belt component in the last quarter of each run (bool, batch shape).

    Without velocities or parameters (a plain displacement series) nothing is known to reverse.
    """
    vx, vy, p = (getattr(result, name, None) for name in ("vx_m_per_s", "vy_m_per_s", "params"))
    shape = np.shape(result.x_m)[:-1]
    if vx is None or vy is None or p is None:
        return np.zeros(shape, dtype=bool)
    get = p.__getitem__ if isinstance(p, dict) else lambda name: getattr(p, name)
    th = belt_thresholds(get("belt_speed"), np.deg2rad(get("theta1_deg")), np.deg2rad(get("theta2_deg")))
    late = slice(vx.shape[-1] * 3 // 4, None)
    vx_max, vy_max = np.max(vx[..., late], axis=-1), np.max(vy[..., late], axis=-1)
    return np.broadcast_to((vx_max > np.minimum(th[..., 0], th[..., 1])) | (vy_max > np.minimum(th[..., 2], th[..., 3])), shape)


def dominant_frequency(result: Any, start_s: float = 0.0, zero_pad: int = 4) -> tuple[Any, Any]:
    """Frequency of the spectrum peak of a transient, at the run's resolution and refined.

    The spectrum is the summed power ``|X|^2 + |Y|^2`` of the Hann-windowed displacements from
    ``start_s`` to the end (mean removed).

    Parameters
    ----------
    result : TransientResult
    start_s : float, s
        Analyse from this time (0: the whole run, as the paper's 0.05 s spectra).
    zero_pad : int
        Zero-padding factor of the refined spectrum (>= 1; rounded up to a power-of-two length).
        At 4 the refined frequency of a clean tone is within 0.01 Hz for 0.05 s.

    Returns
    -------
    peak_hz : float or ndarray of shape (...), Hz
        Largest bin of the plain FFT: resolution ``1 / T`` (20 Hz for 0.05 s).
    refined_hz : float or ndarray of shape (...), Hz
        Peak of the zero-padded spectrum, refined by a parabola through the log power of the
        largest bin and its neighbours.
    """
    t, x, y = _series(result)
    if not (isinstance(zero_pad, (int, np.integer)) and zero_pad >= 1):
        raise ParameterError(f"zero_pad={zero_pad!r} must be an integer >= 1")
    keep = t >= start_s
    if keep.sum() < 8:
        raise ParameterError(f"start_s={start_s} s leaves {int(keep.sum())} samples of the run (0 to {t[-1]:g} s); need >= 8")
    t, x, y = t[keep], x[..., keep], y[..., keep]
    dt = float(np.mean(np.diff(t)))
    window = np.hanning(t.size)
    seg = [(s - s.mean(axis=-1, keepdims=True)) * window for s in (x, y)]
    peak_hz = _peak_bin(seg, t.size, dt)[1]
    # A power of two: 5001 samples (0.05 s at 100 kHz) has the prime factor 1667, slow to transform.
    n_pad = 1 << math.ceil(math.log2(t.size * zero_pad))
    k, _, power = _peak_bin(seg, n_pad, dt)
    k = np.clip(k, 1, power.shape[-1] - 2)
    lp = np.log(np.maximum(np.take_along_axis(power, np.stack([k - 1, k, k + 1], axis=-1), axis=-1), np.finfo(float).tiny))
    denom = lp[..., 0] - 2 * lp[..., 1] + lp[..., 2]
    shift = np.where(denom < 0, 0.5 * (lp[..., 0] - lp[..., 2]) / np.where(denom < 0, denom, -1.0), 0.0)
    refined_hz = (k + shift) / (n_pad * dt)
    if np.ndim(peak_hz) == 0:
        return float(peak_hz), float(refined_hz)
    return peak_hz, refined_hz


def _peak_bin(seg: list[np.ndarray], n_fft: int, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Index and frequency (Hz) of the largest non-DC bin of the summed power, and the power."""
    power = sum(np.abs(np.fft.rfft(s, n=n_fft, axis=-1)) ** 2 for s in seg)
    k = np.argmax(power[..., 1:], axis=-1) + 1
    return k, k / (n_fft * dt), power


def _slope(t: np.ndarray, v: np.ndarray, use: np.ndarray) -> np.ndarray:
    """Least-squares slope of ``v`` (..., n) against ``t`` (n,) over the samples where ``use``."""
    w = use.astype(float)
    n = w.sum(axis=-1)
    tm = (w * t).sum(axis=-1) / n
    vm = (w * v).sum(axis=-1) / n
    dt = t - tm[..., None]
    return (w * dt * (v - vm[..., None])).sum(axis=-1) / (w * dt**2).sum(axis=-1)


def _series(result: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.asarray(result.time_s, dtype=float)
    x, y = np.asarray(result.x_m, dtype=float), np.asarray(result.y_m, dtype=float)
    if t.ndim != 1 or x.shape != y.shape or x.shape[-1:] != t.shape:
        raise DimensionError(f"time_s {t.shape}, x_m {x.shape}, y_m {y.shape}: need (n_t,) and matching (..., n_t)")
    return t, x, y
