"""Fit k1, k2, c1, c2 of the squeal model to a measured mode pair.

With ``m, k3, k4, theta1, theta2`` held, the model at mu = 0 has the characteristic polynomial
``det(lambda^2 M + lambda C + K) = m^2 (lambda^4 + p3 lambda^3 + p2 lambda^2 + p1 lambda + p0)``
with, per unit mass (``g = c / m``, ``k = k / m``, ``s = k12s / m``)::

    g1 + g2                 = p3
    k11 + k22 + g1 g2       = p2
    g1 k22 + g2 k11         = p1
    k11 k22 - s^2           = p0

The measured pair fixes ``p0..p3`` (the polynomial whose roots are the two measured poles and
their conjugates). Writing ``g1, g2 = (p3 +- u) / 2`` and ``k11, k22 = (T -+ v) / 2``, the second
equation gives ``T = p2 - (p3^2 - w) / 4`` with ``w = u^2``, the third ``u v = 2 p1 - p3 T`` and the
fourth ``v^2 = T^2 - 4 (p0 + s^2)``. Eliminating ``v`` leaves a CUBIC in ``w``::

    w (T(w)^2 - 4 (p0 + s^2)) - (2 p1 - p3 T(w))^2 = 0

so every exact solution is found (no multi-start search can miss one): each real root
``w > 0`` gives two solutions ``u = +-sqrt(w)``, mirror images that swap the x and y roles
(``w = 0``, equal damping, gives the two signs of ``v``).
A solution is physically valid when ``k1, k2, c1, c2 > 0``. When none is, a bounded
least-squares fit (log parameters, several starts) returns the best compromise, flagged.

Friction enters the characteristic polynomial only through ``k12 k21`` in ``p0``, which does not
depend on k1, k2, c1, c2: every exact solution therefore has the SAME eigenvalues at every mu
(same root locus, mu_c and squeal frequency). The solutions differ in their mode shapes (which
coordinate moves most in which mode), hence in the non-linear transient.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as P
from scipy.optimize import least_squares

from ..errors import ParameterError
from ..modes import poles_from_modal
from .cea import modes
from .model import PARAMETER_RANGES, SquealParameters, contact_stiffness

FITTED = ("k1", "k2", "c1", "c2")

#: A solution is exact when every frequency and damping ratio matches to this relative error.
EXACT_RTOL = 1e-6


@dataclass(frozen=True)
class PairSolution:
    """One candidate parameter set and how well it reproduces the pair.

    Attributes
    ----------
    params : SquealParameters
        The base with the fitted k1, k2, c1, c2 (only when all are positive; else ``None``).
    values : dict of str to float
        Fitted ``k1, k2`` (N/m), ``c1, c2`` (N s/m), possibly non-positive for invalid solutions.
    frequency_error : tuple of float
        Relative error of the model's natural frequencies ``|lambda| / 2 pi`` at mu = 0 (ascending).
    damping_error : tuple of float
        Relative error of the damping ratios ``-Re / |lambda|``.
    residual : float
        Largest absolute relative error over the four quantities.
    physical : bool
        ``k1, k2, c1, c2 > 0``.
    lower_mode_axis : str
        ``'x'`` or ``'y'``: the coordinate that dominates the lower undamped mode.
    distance_to_base : float
        RMS of ``log(value / base value)`` over k1, k2, c1, c2 (inf for invalid solutions).
    """

    params: SquealParameters | None
    values: dict
    frequency_error: tuple[float, float]
    damping_error: tuple[float, float]
    residual: float
    physical: bool
    lower_mode_axis: str
    distance_to_base: float


@dataclass(frozen=True)
class PairFit:
    """Result of :func:`fit_to_pair`.

    Attributes
    ----------
    params : SquealParameters
        The kept parameter set.
    kept : int
        Index of the kept one in ``solutions``.
    reason : str
        Why it was kept.
    solutions : tuple of PairSolution
        Every exact solution (valid or not, valid first), or, when ``exact`` is False, the
        least-squares best only.
    exact : bool
        A physically valid exact solution exists.
    target_frequencies_hz, target_damping_ratios : tuple of float
        The measured pair, ascending frequency.
    warnings : tuple of str
    """

    params: SquealParameters
    kept: int
    reason: str
    solutions: tuple[PairSolution, ...]
    exact: bool
    target_frequencies_hz: tuple[float, float]
    target_damping_ratios: tuple[float, float]
    warnings: tuple[str, ...] = ()

    @property
    def solution(self) -> PairSolution:
        """The kept solution."""
        return self.solutions[self.kept]

    @property
    def valid_solutions(self) -> tuple[PairSolution, ...]:
        return tuple(s for s in self.solutions if s.physical)


def _check_pair(f1_hz, zeta1, f2_hz, zeta2) -> tuple[np.ndarray, np.ndarray]:
    f = np.array([f1_hz, f2_hz], dtype=float)
    z = np.array([zeta1, zeta2], dtype=float)
    if not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise ParameterError(f"pair frequencies {f.tolist()} Hz must be finite and > 0")
    if not np.all(np.isfinite(z)) or np.any(z <= 0) or np.any(z >= 1):
        raise ParameterError(f"pair damping ratios {z.tolist()} must lie in (0, 1) (a ratio: 0.0608 = 6.08 %)")
    order = np.argsort(f)
    return f[order], z[order]


def _pair_errors(values: dict, base: SquealParameters, f_hz: np.ndarray, zeta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Relative errors of the model's natural frequencies and damping ratios at mu = 0 (ascending)."""
    m = modes({**base.to_dict(), **values}, 0.0)
    order = np.argsort(m.natural_frequency_hz)
    fn, zn = m.natural_frequency_hz[order], m.damping_ratio[order]
    return (fn - f_hz) / f_hz, (zn - zeta) / zeta


def _evaluate(values: dict, base: SquealParameters, f_hz: np.ndarray, zeta: np.ndarray) -> PairSolution:
    """Errors of a candidate against the pair, its validity and its distance to the base."""
    physical = all(values[k] > 0 for k in FITTED)
    ferr, zerr = _pair_errors(values, base, f_hz, zeta)
    k11, k22, k12s = contact_stiffness(values["k1"], values["k2"], base.k3, base.k4,
                                       np.deg2rad(base.theta1_deg), np.deg2rad(base.theta2_deg))
    _, vectors = np.linalg.eigh(np.array([[k11, k12s], [k12s, k22]], dtype=float))
    axis = "x" if abs(vectors[0, 0]) >= abs(vectors[1, 0]) else "y"
    params = None
    distance = math.inf
    if physical:
        in_range = all(PARAMETER_RANGES[k][0] <= values[k] <= PARAMETER_RANGES[k][1] for k in FITTED)
        if in_range:
            params = base.with_values(**values)
        distance = float(np.sqrt(np.mean([math.log(values[k] / getattr(base, k)) ** 2 if getattr(base, k) > 0 else 0.0 for k in FITTED])))
        physical = in_range
    return PairSolution(
        params=params,
        values={k: float(values[k]) for k in FITTED},
        frequency_error=(float(ferr[0]), float(ferr[1])),
        damping_error=(float(zerr[0]), float(zerr[1])),
        residual=float(np.max(np.abs(np.r_[ferr, zerr]))),
        physical=physical,
        lower_mode_axis=axis,
        distance_to_base=distance,
    )


def exact_solutions(f_hz: np.ndarray, zeta: np.ndarray, base: SquealParameters) -> list[dict]:
    """Every real ``(k1, k2, c1, c2)`` giving the model exactly the poles of the pair (see module doc).

    Parameters
    ----------
    f_hz : ndarray of float, shape (2,)
        Natural frequencies, Hz.
    zeta : ndarray of float, shape (2,)
        Damping ratios.
    base : SquealParameters
        Source of m, k3, k4, theta1, theta2.

    Returns
    -------
    list of dict
        ``{'k1', 'k2', 'c1', 'c2'}`` in SI units, deduplicated; possibly non-positive (validity is checked by the caller).
    """
    # Scale time by omega_ref so that every coefficient is O(1): np.roots stays accurate.
    omega_ref = 2 * np.pi * math.sqrt(f_hz[0] * f_hz[1])
    poles = poles_from_modal(f_hz, zeta) / omega_ref
    _, p3, p2, p1, p0 = np.real(np.poly(np.r_[poles, poles.conj()]))
    k11c, k22c, k12s = contact_stiffness(0.0, 0.0, base.k3, base.k4, np.deg2rad(base.theta1_deg), np.deg2rad(base.theta2_deg))
    scale_k = base.m * omega_ref**2
    a, b, s = float(k11c) / scale_k, float(k22c) / scale_k, float(k12s) / scale_k
    q = p0 + s**2
    t_of_w = np.array([p2 - p3**2 / 4, 0.25])  # T(w), ascending coefficients
    cubic = P.polysub(P.polymul([0.0, 1.0], P.polysub(P.polymul(t_of_w, t_of_w), [4 * q])),
                      P.polypow(P.polysub([2 * p1], p3 * t_of_w), 2))
    def equations(x):
        # Relative residuals of the four coefficient equations (p3 and p1 scale with the damping).
        g1, g2, k11, k22 = x
        return np.array([(g1 + g2) / p3 - 1, (k11 + k22 + g1 * g2) / p2 - 1,
                         (g1 * k22 + g2 * k11) / p1 - 1, (k11 * k22 - s**2) / p0 - 1])

    def jacobian(x):
        g1, g2, k11, k22 = x
        return np.array([[1 / p3, 1 / p3, 0, 0], [g2 / p2, g1 / p2, 1 / p2, 1 / p2],
                         [k22 / p1, k11 / p1, g2 / p1, g1 / p1], [0, 0, k22 / p0, k11 / p0]])

    found: list[np.ndarray] = []
    for w in P.polyroots(cubic):
        # The roots in [0, p3^2] are tiny beside the others when the damping is light, so their
        # absolute round-off (~1e-16 of the largest root) can flip signs or add an imaginary
        # part: keep near-real roots, try every sign of u and v, and polish by Newton below.
        if abs(w.imag) > 1e-9 * max(1.0, abs(w)) or w.real < -1e-9 * max(1.0, abs(w)):
            continue
        w = max(w.real, 0.0)
        t = P.polyval(w, t_of_w)
        u, v = math.sqrt(w), math.sqrt(max(t**2 - 4 * q, 0.0))
        for su, sv in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
            x0 = np.array([(p3 + su * u) / 2, (p3 - su * u) / 2, (t - sv * v) / 2, (t + sv * v) / 2])
            x = least_squares(equations, x0, jac=jacobian, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15).x
            if np.max(np.abs(equations(x))) > 1e-10:
                continue  # a wrong sign pairing: not a solution
            if not any(np.allclose(x, f, rtol=1e-8, atol=1e-8 * p3) for f in found):
                found.append(x)
    return [{"k1": (x[2] - a) * scale_k, "k2": (x[3] - b) * scale_k,
             "c1": x[0] * base.m * omega_ref, "c2": x[1] * base.m * omega_ref} for x in found]


def _least_squares_best(f_hz, zeta, base: SquealParameters, starts: list[dict]) -> dict:
    """Best positive (k1, k2, c1, c2) in the least-squares sense (relative errors), multi-start."""
    low = np.log([PARAMETER_RANGES["k1"][0], PARAMETER_RANGES["k2"][0], 1e-6, 1e-6])
    high = np.log([PARAMETER_RANGES[k][1] for k in FITTED])

    def residuals(x):
        return np.concatenate(_pair_errors(dict(zip(FITTED, np.exp(x))), base, f_hz, zeta))

    best, best_cost = None, math.inf
    for start in starts:
        x0 = np.clip(np.log([max(abs(start[k]), 1e-3) for k in FITTED]), low + 1e-9, high - 1e-9)
        result = least_squares(residuals, x0, bounds=(low, high), x_scale=1.0, max_nfev=200)
        if result.cost < best_cost:
            best, best_cost = result.x, result.cost
    return dict(zip(FITTED, np.exp(best)))


def fit_to_pair(f1_hz: float, zeta1: float, f2_hz: float, zeta2: float, base: SquealParameters) -> PairFit:
    """Solve k1, k2, c1, c2 so the model's modes at mu = 0 equal the measured pair.

    Natural frequency and damping follow the ModalModel definitions (``|lambda| / 2 pi`` and
    ``-Re(lambda) / |lambda|``). Every exact solution is computed from a cubic (module
    docstring); among the physically valid ones the kept solution is the one whose lower mode
    lies along the same axis as the base model's (the x/y roles of the drum modes stay as in
    the base), and of those the closest to the base in RMS log ratio of k1, k2, c1, c2.

    Parameters
    ----------
    f1_hz, f2_hz : float
        Natural frequencies of the pair, Hz (any order).
    zeta1, zeta2 : float
        Their damping ratios (0.0608 = 6.08 %).
    base : SquealParameters
        Supplies m, k3, k4, theta1, theta2, N, VB, and the reference for choosing a solution.

    Returns
    -------
    PairFit
        ``exact`` False (with a warning) when no valid exact solution exists; then the
        least-squares best positive parameters.
    """
    f_hz, zeta = _check_pair(f1_hz, zeta1, f2_hz, zeta2)
    target = dict(target_frequencies_hz=tuple(map(float, f_hz)), target_damping_ratios=tuple(map(float, zeta)))
    candidates = [_evaluate(v, base, f_hz, zeta) for v in exact_solutions(f_hz, zeta, base)]
    candidates = [c for c in candidates if c.residual < EXACT_RTOL]
    valid = sorted((c for c in candidates if c.physical), key=lambda c: c.distance_to_base)
    invalid = [c for c in candidates if not c.physical]
    base_axis = _evaluate({k: getattr(base, k) for k in FITTED}, base, f_hz, zeta).lower_mode_axis
    if valid:
        same_axis = [c for c in valid if c.lower_mode_axis == base_axis]
        kept_solution = (same_axis or valid)[0]
        n = len(valid)
        if n == 1:
            reason = "the only physically valid exact solution (k1, k2, c1, c2 > 0)"
        elif same_axis:
            reason = (f"of {n} valid exact solutions (same eigenvalues at every mu, other mode shapes), its lower mode "
                      f"is along {base_axis} as in the base model, and it is the closest to the base "
                      f"(RMS log ratio {kept_solution.distance_to_base:.3f})")
        else:
            reason = (f"of {n} valid exact solutions (same eigenvalues at every mu, other mode shapes), "
                      f"the closest to the base (RMS log ratio {kept_solution.distance_to_base:.3f})")
        solutions = tuple(valid + invalid)
        return PairFit(params=kept_solution.params, kept=solutions.index(kept_solution), reason=reason,
                       solutions=solutions, exact=True, **target)
    starts = [{k: getattr(base, k) for k in FITTED}] + [c.values for c in invalid]
    starts += [{"k1": base.k1 * fk, "k2": base.k2 * fk, "c1": base.c1 * fc, "c2": base.c2 * fc}
               for fk, fc in ((0.1, 1.0), (10.0, 1.0), (1.0, 0.1), (1.0, 10.0))]
    best = _evaluate(_least_squares_best(f_hz, zeta, base, starts), base, f_hz, zeta)
    warning = (f"no exact solution with positive k1, k2, c1, c2 for the pair {f_hz.tolist()} Hz, "
               f"damping {zeta.tolist()} (with m, k3, k4, theta1, theta2 of the base): the least-squares best "
               f"leaves frequency errors {100 * best.frequency_error[0]:+.2f} %, {100 * best.frequency_error[1]:+.2f} % "
               f"and damping errors {100 * best.damping_error[0]:+.1f} %, {100 * best.damping_error[1]:+.1f} % (relative)")
    if best.params is None:
        raise ParameterError(f"{warning}; and its parameters {best.values} are outside the physical ranges")
    return PairFit(params=best.params, kept=0, reason="least-squares best (no exact solution)", solutions=(best,),
                   exact=False, warnings=(warning,), **target)
