"""Parametric studies of the 2-DOF squeal model: friction sweeps and stability maps.

Every study is a plain function on :class:`~modaltool.squeal.model.SquealParameters` plus
*overrides*: a mapping from a study variable to an array of values, broadcast against each other,
that replaces the parameter of the same name at every point. Study variables are

- any :class:`SquealParameters` field (``m, c1, c2, k1 .. k4, normal_load, belt_speed,
  theta1_deg, theta2_deg``; SI units, angles in degrees),
- ``mu``: friction coefficient,
- ``zeta``: coordinate damping ratio, setting ``c_i = 2 zeta sqrt(m k_ii)`` with the in-contact
  diagonal stiffness ``k_ii`` (:func:`damping_for_ratio`); at mu = 0 this is close to the modal
  damping ratio (Teoh 2013 values: 1.46 % / 1.15 % coordinate vs 1.50 % / 1.18 % modal),
- ``contact_scale``: factor on both contact stiffnesses ``k3, k4``.

CEA studies are evaluated for all points at once (batched eigenvalues of ``(..., 4, 4)`` state
matrices). Classification of the least stable eigenvalue (largest real part) follows the paper:
*flutter* is a complex pair with positive real part (squeal, at ``Im / 2 pi``); *divergence* is a
real eigenvalue > 0 (a static instability, not squeal).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
from scipy.optimize import brentq

from ..errors import DimensionError, ParameterError
from .model import PARAMETER_RANGES, SquealParameters, contact_stiffness, state_matrix, system_matrices

#: Study variables that are not SquealParameters fields, with their range and unit.
EXTRA_VARIABLES: dict[str, tuple[float, float, str]] = {
    "mu": (0.0, 2.0, "-"),
    "zeta": (0.0, 2.0, "-"),
    "contact_scale": (0.0, 100.0, "-"),
}
STUDY_VARIABLES: dict[str, tuple[float, float, str]] = {**PARAMETER_RANGES, **EXTRA_VARIABLES}


def check_overrides(overrides: Mapping[str, object]) -> dict[str, np.ndarray]:
    """Validate study variables: known names, finite values in their physical range.

    Returns
    -------
    dict of str to ndarray of float
        New arrays (the caller's are never modified), not yet broadcast.
    """
    unknown = sorted(set(overrides) - set(STUDY_VARIABLES))
    if unknown:
        raise ParameterError(f"unknown study variable(s) {unknown}; known: {sorted(STUDY_VARIABLES)}")
    if "zeta" in overrides and ({"c1", "c2"} & set(overrides)):
        raise ParameterError("give either zeta or c1/c2, not both: zeta sets c1 and c2")
    checked = {}
    for name, value in overrides.items():
        arr = np.array(value, dtype=float)
        low, high, unit = STUDY_VARIABLES[name]
        bad = ~np.isfinite(arr) | (arr < low) | (arr > high)
        if bad.any():
            raise ParameterError(
                f"study variable {name}={float(arr[bad].ravel()[0])!r} {unit} is outside the physical range [{low:g}, {high:g}] {unit}"
            )
        checked[name] = arr
    try:
        np.broadcast_shapes(*(a.shape for a in checked.values()))
    except ValueError:
        shapes = {k: v.shape for k, v in checked.items()}
        raise DimensionError(f"study variables do not broadcast together: {shapes}") from None
    return checked


def damping_for_ratio(zeta, m, k1, k2, k3, k4, theta1, theta2) -> tuple[np.ndarray, np.ndarray]:
    """Dampers ``c1, c2`` (N s/m) giving coordinate damping ratio ``zeta`` in x and y.

    ``c_i = 2 zeta sqrt(m k_ii)`` with ``k_ii`` the diagonal of the in-contact stiffness
    (``k11 = k1 + k3 sin^2 theta1 + k4 sin^2 theta2``, ``k22`` likewise). Angles in radians;
    all arguments broadcast.
    """
    k11, k22, _ = contact_stiffness(k1, k2, k3, k4, theta1, theta2)
    return 2 * zeta * np.sqrt(m * k11), 2 * zeta * np.sqrt(m * k22)


def model_arguments(params: SquealParameters, overrides: Mapping[str, object]) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Keyword arguments of :func:`system_matrices` and ``mu`` for ``params`` with ``overrides``.

    Returns
    -------
    kwargs : dict of str to ndarray
        ``m, c1, c2, k1 .. k4, theta1, theta2`` (radians), each broadcastable to the study shape.
    mu : ndarray of float
        Friction coefficient (0 when not overridden).
    """
    o = check_overrides(overrides)
    values = {**params.to_dict(), **{k: v for k, v in o.items() if k in PARAMETER_RANGES}}
    scale = o.get("contact_scale", 1.0)
    kwargs = {name: np.asarray(values[name], dtype=float) for name in ("m", "c1", "c2", "k1", "k2")}
    kwargs["k3"] = np.asarray(values["k3"] * scale)
    kwargs["k4"] = np.asarray(values["k4"] * scale)
    kwargs["theta1"] = np.deg2rad(values["theta1_deg"])
    kwargs["theta2"] = np.deg2rad(values["theta2_deg"])
    if "zeta" in o:
        geometry = {k: kwargs[k] for k in ("m", "k1", "k2", "k3", "k4", "theta1", "theta2")}
        kwargs["c1"], kwargs["c2"] = damping_for_ratio(o["zeta"], **geometry)
    return kwargs, np.asarray(o.get("mu", 0.0), dtype=float)


def eigenvalues(params: SquealParameters, **overrides) -> np.ndarray:
    """Complex eigenvalues (1/s) of the steady-sliding model at every study point.

    Returns
    -------
    ndarray of complex, shape (*study_shape, 4)
        ``study_shape`` is the broadcast shape of the overrides; conjugate pairs ``sigma +- i omega``.
    """
    kwargs, mu = model_arguments(params, overrides)
    return np.linalg.eigvals(state_matrix(*system_matrices(**kwargs, mu=mu)))


@dataclass(frozen=True)
class Stability:
    """The least stable eigenvalue at each study point and its classification.

    Attributes
    ----------
    max_real_part : ndarray of float, shape (*study_shape), 1/s
        Largest real part over the four eigenvalues (> 0: unstable).
    frequency_hz : ndarray of float, shape (*study_shape), Hz
        ``|Im| / 2 pi`` of that eigenvalue (0 for a real eigenvalue).
    flutter : ndarray of bool, shape (*study_shape)
        Unstable through a complex pair: squeal at ``frequency_hz``.
    divergence : ndarray of bool, shape (*study_shape)
        Unstable through a real eigenvalue: static instability, not squeal.
    """

    max_real_part: np.ndarray
    frequency_hz: np.ndarray
    flutter: np.ndarray
    divergence: np.ndarray

    @property
    def unstable(self) -> np.ndarray:
        return self.max_real_part > 0

    @property
    def n_flutter(self) -> int:
        return int(np.count_nonzero(self.flutter))

    @property
    def n_divergence(self) -> int:
        return int(np.count_nonzero(self.divergence))


def classify(eigs: np.ndarray) -> Stability:
    """Classify eigenvalues ``(..., n)`` by their least stable member (see :class:`Stability`).

    LAPACK returns the eigenvalues of a real matrix either as exact conjugate pairs or with an
    imaginary part of exactly 0, so a real eigenvalue is told by ``Im == 0`` without a tolerance.
    """
    lead = np.take_along_axis(eigs, np.argmax(eigs.real, axis=-1)[..., None], axis=-1)[..., 0]
    unstable = lead.real > 0
    is_real = lead.imag == 0
    return Stability(
        max_real_part=lead.real,
        frequency_hz=np.abs(lead.imag) / (2 * np.pi),
        flutter=unstable & ~is_real,
        divergence=unstable & is_real,
    )


def stability(params: SquealParameters, **overrides) -> Stability:
    """CEA stability of every study point (vectorised; see module docstring for the variables)."""
    return classify(eigenvalues(params, **overrides))


def stability_threshold(params: SquealParameters, name: str, low: float, high: float, xtol: float = 1e-10, **fixed) -> float:
    """Value of study variable ``name`` in ``[low, high]`` where the max real part crosses zero.

    Direct root finding (brentq) on the CEA, with the other study variables held at ``fixed``
    (scalars). The bracket must contain exactly the crossing wanted: the max real part must
    change sign between ``low`` and ``high``.
    """
    def margin(value: float) -> float:
        return float(stability(params, **fixed, **{name: value}).max_real_part)

    f_low, f_high = margin(low), margin(high)
    if np.sign(f_low) == np.sign(f_high):
        raise ParameterError(
            f"no stability change of {name} in [{low:g}, {high:g}]: max real part {f_low:.4g} and {f_high:.4g} 1/s"
        )
    return float(brentq(margin, low, high, xtol=xtol, rtol=4 * np.finfo(float).eps))


@dataclass(frozen=True)
class StabilityMap:
    """A 2-D CEA map over study variables ``x_name`` and ``y_name``.

    Attributes
    ----------
    x_name, y_name : str
        Study variables on the axes (units as in the module docstring).
    x, y : ndarray of float, shape (n_x,), (n_y,)
    stability : Stability
        Fields shaped (n_x, n_y).
    fixed : dict of str to float
        Study variables held constant (for example ``{"mu": 0.5}``).
    """

    x_name: str
    y_name: str
    x: np.ndarray
    y: np.ndarray
    stability: Stability
    fixed: dict


def grid_axis(name: str, start: float, stop: float, num: int) -> np.ndarray:
    """An evenly spaced axis of ``num`` values from ``start`` to ``stop`` for a study variable."""
    if num < 1 or (num > 1 and not start < stop):
        raise ParameterError(f"axis {name}: need start < stop and num >= 1, got {start:g}:{stop:g}:{num}")
    axis = np.linspace(start, stop, int(num))
    check_overrides({name: axis})
    return axis


def stability_map(params: SquealParameters, x_name: str, x, y_name: str, y, **fixed) -> StabilityMap:
    """CEA map over two study variables (any pair: ``theta1_deg`` x ``theta2_deg``, ``mu`` x ``k3`` ...).

    Parameters
    ----------
    x, y : array_like of float, shape (n_x,), (n_y,)
    **fixed : float
        Other study variables held constant, e.g. ``mu=0.5``.
    """
    if x_name == y_name:
        raise ParameterError(f"the two map axes must differ, both are {x_name!r}")
    x, y = np.array(x, dtype=float).ravel(), np.array(y, dtype=float).ravel()
    result = stability(params, **fixed, **{x_name: x[:, None], y_name: y[None, :]})
    return StabilityMap(x_name, y_name, x, y, result, {k: float(v) for k, v in fixed.items()})


def cop_map(params: SquealParameters, mu: float, theta_deg=np.arange(35.0, 146.0)) -> StabilityMap:
    """Centre-of-pressure map ``theta1 x theta2`` at friction ``mu`` (paper Fig. 13), from CEA.

    ``theta_deg`` (degrees, shape (n,)) is used on both axes; default 35-145 deg at 1 deg steps.
    """
    return stability_map(params, "theta1_deg", theta_deg, "theta2_deg", theta_deg, mu=mu)


@dataclass(frozen=True)
class RootLocus:
    """Frequencies and real parts of both modes versus friction coefficient (CEA).

    Attributes
    ----------
    mu : ndarray of float, shape (n_mu,)
    frequency_hz : ndarray of float, shape (n_mu, 2), Hz
        ``Im(lambda) / 2 pi`` of the eigenvalues with ``Im >= 0``, ascending per row.
    real_part : ndarray of float, shape (n_mu, 2), 1/s
        Matching real parts.
    critical_mu : float or None
        Smallest mu of the sweep range where a real part crosses zero (brentq), None if none.
    """

    mu: np.ndarray
    frequency_hz: np.ndarray
    real_part: np.ndarray
    critical_mu: float | None


def root_locus(params: SquealParameters, mu, **fixed) -> RootLocus:
    """Root locus over friction coefficients ``mu`` (shape (n_mu,), ascending)."""
    mu = np.array(mu, dtype=float).ravel()
    if mu.size < 2 or np.any(np.diff(mu) <= 0):
        raise ParameterError(f"mu must be at least two ascending values, got {mu.tolist()[:5]}")
    eigs = eigenvalues(params, **fixed, mu=mu)
    # keep the upper half-plane member of each pair; a real pair (divergence) keeps both
    order = np.argsort(-eigs.imag, axis=-1)[..., :2]
    upper = np.take_along_axis(eigs, order, axis=-1)
    by_freq = np.argsort(upper.imag, axis=-1)
    upper = np.take_along_axis(upper, by_freq, axis=-1)
    margin = eigs.real.max(axis=-1)
    crossing = np.flatnonzero((margin[:-1] <= 0) & (margin[1:] > 0))
    critical = None
    if crossing.size:
        i = crossing[0]
        critical = stability_threshold(params, "mu", mu[i], mu[i + 1], **fixed)
    return RootLocus(mu, upper.imag / (2 * np.pi), upper.real, critical)


def stability_fields(params: SquealParameters, points: dict, options: dict) -> dict[str, np.ndarray]:
    """Point function for :func:`modaltool.squeal.runner.run_chunked`: CEA at ``points``.

    ``options["fixed"]`` (optional) holds scalar study variables shared by all points.
    Returns the :class:`Stability` fields as arrays shaped like the points.
    """
    s = stability(params, **options.get("fixed", {}), **points)
    return {"max_real_part": s.max_real_part, "frequency_hz": s.frequency_hz, "flutter": s.flutter, "divergence": s.divergence}


def stability_from_fields(fields: Mapping[str, np.ndarray], shape: tuple[int, ...]) -> Stability:
    """Rebuild a :class:`Stability` of ``shape`` from :func:`stability_fields` outputs."""
    return Stability(**{k: np.asarray(fields[k]).reshape(shape) for k in ("max_real_part", "frequency_hz", "flutter", "divergence")})
