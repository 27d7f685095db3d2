"""Parameters and system matrices of the 2-DOF drum-brake squeal model.

See ``docs/model.md`` (and ``shared/spec/squeal-model.md``): a drum of mass ``m`` moving in x and
y, grounded by ``k1, c1`` (x) and ``k2, c2`` (y), touched by two shoes of contact stiffness
``k3`` (at ``theta1`` from the y axis) and ``k4`` (at ``theta2``). Linearised in steady sliding,
friction adds the non-symmetric stiffness terms below.

All functions broadcast: any argument may be an array, and the matrices come back shaped
``(..., 2, 2)`` over the broadcast shape, so stability maps need no Python loop.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import numpy as np

from ..errors import ParameterError

#: Physically sensible ranges (SI) used to refuse typos such as k1 = 0 or m = 4.3e6.
PARAMETER_RANGES: dict[str, tuple[float, float, str]] = {
    "m": (1e-3, 1e4, "kg"),
    "c1": (0.0, 1e7, "N s/m"),
    "c2": (0.0, 1e7, "N s/m"),
    "k1": (1.0, 1e12, "N/m"),
    "k2": (1.0, 1e12, "N/m"),
    "k3": (0.0, 1e12, "N/m"),
    "k4": (0.0, 1e12, "N/m"),
    "normal_load": (0.0, 1e6, "N"),
    "belt_speed": (1e-6, 100.0, "m/s"),
    "theta1_deg": (0.0, 180.0, "deg"),
    "theta2_deg": (0.0, 180.0, "deg"),
}


@dataclass(frozen=True)
class SquealParameters:
    """Parameters of the 2-DOF model, SI units (angles in degrees, measured from the y axis).

    Attributes
    ----------
    m : float, kg
    c1, c2 : float, N s/m (x and y damping)
    k1, k2 : float, N/m (drum stiffness in x and y)
    k3, k4 : float, N/m (contact stiffness, right and left shoe)
    normal_load : float, N (N1 = N2 = N)
    belt_speed : float, m/s (VB, drum surface speed)
    theta1_deg, theta2_deg : float, degrees (centres of pressure)
    """

    m: float
    c1: float
    c2: float
    k1: float
    k2: float
    k3: float
    k4: float
    normal_load: float
    belt_speed: float
    theta1_deg: float
    theta2_deg: float

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ParameterError(f"parameter {f.name}={value!r} is not a number") from None
            low, high, unit = PARAMETER_RANGES[f.name]
            if not math.isfinite(value) or not low <= value <= high:
                raise ParameterError(f"parameter {f.name}={value!r} {unit} is outside the physical range [{low:g}, {high:g}] {unit}")
            object.__setattr__(self, f.name, value)

    def with_values(self, **changes: float) -> "SquealParameters":
        """A copy with some parameters changed (validated again)."""
        unknown = set(changes) - set(PARAMETER_RANGES)
        if unknown:
            raise ParameterError(f"unknown parameter(s) {sorted(unknown)}; known: {sorted(PARAMETER_RANGES)}")
        return replace(self, **changes)

    def to_dict(self) -> dict[str, float]:
        """The parameters by field name, SI units (angles in degrees)."""
        return asdict(self)

    def arrays(self) -> dict[str, Any]:
        """Keyword arguments for :func:`system_matrices` (angles converted to radians)."""
        d = asdict(self)
        return {
            "m": d["m"], "c1": d["c1"], "c2": d["c2"], "k1": d["k1"], "k2": d["k2"],
            "k3": d["k3"], "k4": d["k4"],
            "theta1": np.deg2rad(d["theta1_deg"]), "theta2": np.deg2rad(d["theta2_deg"]),
        }


#: Paper Table 2 (Teoh, Ripin, Abdul Hamid 2013).
TEOH2013 = SquealParameters(
    m=4.30, c1=1628.0, c2=1224.0, k1=65e6, k2=48e6, k3=790e6, k4=480e6,
    normal_load=600.0, belt_speed=0.4, theta1_deg=35.0, theta2_deg=115.0,
)

PRESETS: dict[str, SquealParameters] = {"teoh2013": TEOH2013}


def contact_stiffness(k1, k2, k3, k4, theta1, theta2) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Symmetric stiffness terms ``k11, k22, k12s`` (N/m) with the shoes in contact.

    Angles in radians from the y axis; arguments broadcast.
    """
    s1, c1_, s2, c2_ = np.sin(theta1), np.cos(theta1), np.sin(theta2), np.cos(theta2)
    k11 = k1 + k3 * s1**2 + k4 * s2**2
    k22 = k2 + k3 * c1_**2 + k4 * c2_**2
    k12s = k3 * s1 * c1_ + k4 * s2 * c2_
    return np.asarray(k11), np.asarray(k22), np.asarray(k12s)


def friction_stiffness(k3, k4, theta1, theta2) -> tuple[np.ndarray, np.ndarray]:
    """Friction coupling per unit mu: ``(kfx, kfy)`` with ``FFx = mu kfx y``, ``FFy = mu kfy x`` in steady sliding.

    ``kfx = k3 cos^2 theta1 - k4 cos^2 theta2``, ``kfy = k3 sin^2 theta1 - k4 sin^2 theta2`` (N/m).
    """
    kfx = k3 * np.cos(theta1) ** 2 - k4 * np.cos(theta2) ** 2
    kfy = k3 * np.sin(theta1) ** 2 - k4 * np.sin(theta2) ** 2
    return np.asarray(kfx), np.asarray(kfy)


def belt_thresholds(belt_speed, theta1, theta2) -> np.ndarray:
    """Belt-velocity components ``|VB cos t1|, |VB cos t2|, |VB sin t1|, |VB sin t2|`` (m/s), shape (..., 4).

    The friction term of a shoe reverses (its sgn turns negative) when the drum velocity in x
    (first two) or y (last two) exceeds its component. Angles in radians; arguments broadcast.
    """
    vb = np.asarray(belt_speed, dtype=float)
    return np.abs(np.stack(np.broadcast_arrays(vb * np.cos(theta1), vb * np.cos(theta2), vb * np.sin(theta1), vb * np.sin(theta2)), axis=-1))


def system_matrices(m, c1, c2, k1, k2, k3, k4, theta1, theta2, mu=0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, damping and linearised stiffness matrices ``M, C, K(mu)`` of the steady-sliding model.

    Parameters
    ----------
    m, c1, c2, k1, k2, k3, k4 : float or ndarray (SI)
    theta1, theta2 : float or ndarray, radians from the y axis
    mu : float or ndarray, friction coefficient

    Returns
    -------
    M, C, K : ndarray of float, shape (..., 2, 2)
        Over the broadcast shape of the inputs. ``K`` is non-symmetric for ``mu != 0``:
        ``K = [[k11, k12s - mu kfx], [k12s - mu kfy, k22]]``.
    """
    m, c1, c2, mu = (np.asarray(v, dtype=float) for v in (m, c1, c2, mu))
    k11, k22, k12s = contact_stiffness(k1, k2, k3, k4, theta1, theta2)
    kfx, kfy = friction_stiffness(k3, k4, theta1, theta2)
    shape = np.broadcast_shapes(m.shape, c1.shape, c2.shape, mu.shape, k11.shape, k22.shape, k12s.shape, kfx.shape, kfy.shape)
    zeros = np.zeros(shape)
    M = np.empty(shape + (2, 2))
    M[..., 0, 0], M[..., 1, 1], M[..., 0, 1], M[..., 1, 0] = m + zeros, m + zeros, zeros, zeros
    C = np.empty(shape + (2, 2))
    C[..., 0, 0], C[..., 1, 1], C[..., 0, 1], C[..., 1, 0] = c1 + zeros, c2 + zeros, zeros, zeros
    K = np.empty(shape + (2, 2))
    K[..., 0, 0] = k11 + zeros
    K[..., 1, 1] = k22 + zeros
    K[..., 0, 1] = k12s - mu * kfx
    K[..., 1, 0] = k12s - mu * kfy
    return M, C, K


def state_matrix(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> np.ndarray:
    """First-order state matrix ``A`` (..., 4, 4) of ``M q'' + C q' + K q = 0`` with state ``[q, q']``."""
    Minv = np.linalg.inv(M)
    shape = K.shape[:-2]
    A = np.zeros(shape + (4, 4))
    A[..., 0:2, 2:4] = np.eye(2)
    A[..., 2:4, 0:2] = -Minv @ K
    A[..., 2:4, 2:4] = -Minv @ C
    return A
