"""Stabilization diagram data: each pole of each order compared with the poles of the previous order.

A pole of order ``n`` is paired one-to-one with a pole of the previous computed order (each
previous pole used at most once; :func:`scipy.optimize.linear_sum_assignment` on a combined
frequency / damping / participation distance), and then labelled with named booleans:

* ``physical``: inside the band, ``0 < damping <= max_damping``;
* ``freq_stable``: the paired pole's natural frequency is within ``frequency_tol`` (relative);
* ``damp_stable``: frequency-stable and the damping ratio within ``damping_tol`` (relative);
* ``vector_stable``: frequency-stable and the participation-vector MAC ``>= vector_mac_tol``
  (always true with one reference, where the participation factor is a scalar);
* ``stable`` (property): all of these.

A pole with ``freq_stable`` false is "new". Only physical poles are paired: a non-physical pole
of the previous order never makes a pole stable.

References: B. Peeters et al. (2004), "The PolyMAX frequency-domain method", Shock and Vibration
11, 395-409 (the o/f/d/v/s labels of the stabilization chart).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.optimize import linear_sum_assignment

from ..errors import ParameterError
from ..mac import mac
from ..modes import modal_from_poles
from .plscf import PolesByOrder

__all__ = ["StabilityCriteria", "StabilizationDiagram", "stabilization_diagram", "pole_distance"]

#: Distances above this many tolerances are all alike for pairing (the pair is not stable anyway)
_DISTANCE_CAP = 10.0


@dataclass(frozen=True)
class StabilityCriteria:
    """Tolerances of the stabilization diagram.

    Attributes
    ----------
    frequency_tol : float
        Relative natural-frequency change allowed between orders (0.01 = 1 %).
    damping_tol : float
        Relative damping-ratio change allowed between orders (0.05 = 5 %).
    vector_mac_tol : float
        Lowest MAC between the participation vectors of paired poles (0..1).
    max_damping : float
        Highest physical damping ratio; poles with damping ``<= 0`` or above it, or outside the
        band, are not physical.
    """

    frequency_tol: float = 0.01
    damping_tol: float = 0.05
    vector_mac_tol: float = 0.98
    max_damping: float = 0.20

    def __post_init__(self) -> None:
        for name in ("frequency_tol", "damping_tol"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ParameterError(f"{name} must be > 0, got {value!r}")
        if not 0.0 <= self.vector_mac_tol <= 1.0:
            raise ParameterError(f"vector_mac_tol must lie in 0..1, got {self.vector_mac_tol!r}")
        if not 0.0 < self.max_damping <= 1.0:
            raise ParameterError(f"max_damping must lie in (0, 1], got {self.max_damping!r}")


def pole_distance(
    frequency_a: np.ndarray,
    damping_a: np.ndarray,
    participation_a: np.ndarray,
    frequency_b: np.ndarray,
    damping_b: np.ndarray,
    participation_b: np.ndarray,
    criteria: StabilityCriteria,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Relative differences of every pole ``a`` to every pole ``b`` and their combined distance.

    Each difference is measured in units of its tolerance and capped, so the combined distance
    ranks close pairs and treats every far pair alike.

    Parameters
    ----------
    frequency_a, damping_a : ndarray of float, shape (n_a,)
        Hz and damping ratio.
    participation_a : ndarray of complex, shape (n_references, n_a)
    frequency_b, damping_b : ndarray of float, shape (n_b,)
    participation_b : ndarray of complex, shape (n_references, n_b)
    criteria : StabilityCriteria

    Returns
    -------
    frequency_change, damping_change : ndarray of float, shape (n_a, n_b)
        ``|a - b| / b``.
    vector_mac : ndarray of float, shape (n_a, n_b)
        MAC of the participation vectors (all 1 with one reference).
    distance : ndarray of float, shape (n_a, n_b)
    """
    df = np.abs(frequency_a[:, None] - frequency_b[None, :]) / frequency_b[None, :]
    dz = np.abs(damping_a[:, None] - damping_b[None, :]) / damping_b[None, :]
    vmac = mac(participation_a, participation_b)
    distance = (
        np.minimum(df / criteria.frequency_tol, _DISTANCE_CAP)
        + np.minimum(dz / criteria.damping_tol, _DISTANCE_CAP)
        + np.minimum((1 - vmac) / max(1 - criteria.vector_mac_tol, 1e-12), _DISTANCE_CAP)
    )
    return df, dz, vmac, distance


@dataclass(frozen=True, eq=False)
class StabilizationDiagram:
    """One row per pole of every order, with its stability labels.

    Attributes
    ----------
    order : ndarray of int, shape (n_poles,)
        Model order the pole belongs to.
    pole : ndarray of complex, shape (n_poles,)
        rad/s, upper half plane.
    frequency_hz : ndarray of float, shape (n_poles,)
        Undamped natural frequency ``|pole| / 2 pi``, Hz.
    damping_ratio : ndarray of float, shape (n_poles,)
    participation : ndarray of complex, shape (n_references, n_poles)
        Unit-norm participation factors.
    physical, freq_stable, damp_stable, vector_stable : ndarray of bool, shape (n_poles,)
        See the module docstring.
    paired : ndarray of int, shape (n_poles,)
        Row of the previous-order pole paired with this one, -1 when unpaired.
    computed_orders : ndarray of int, shape (n_orders,)
        Every order the poles came from, including orders without an upper-half-plane pole
        (default: the distinct values of ``order``).
    criteria : StabilityCriteria
    band_hz : tuple of float
        ``(low, high)`` Hz.
    """

    order: np.ndarray
    pole: np.ndarray
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    participation: np.ndarray
    physical: np.ndarray
    freq_stable: np.ndarray
    damp_stable: np.ndarray
    vector_stable: np.ndarray
    criteria: StabilityCriteria
    band_hz: tuple[float, float]
    paired: np.ndarray | None = None
    computed_orders: np.ndarray | None = None

    @property
    def stable(self) -> np.ndarray:
        """Physical and stable in frequency, damping and participation vector, bool (n_poles,)."""
        return self.physical & self.freq_stable & self.damp_stable & self.vector_stable

    @property
    def orders(self) -> np.ndarray:
        """The orders computed, ascending, int (n_orders,)."""
        return np.unique(self.order) if self.computed_orders is None else np.asarray(self.computed_orders)

    @property
    def category(self) -> np.ndarray:
        """A readable label per pole for plots and tables, str (n_poles,).

        ``'not physical'``, ``'new'``, ``'frequency'``, ``'frequency+damping'``,
        ``'frequency+vector'`` or ``'stable'``.
        """
        out = np.full(self.order.shape, "new", dtype=object)
        out[self.freq_stable] = "frequency"
        out[self.freq_stable & self.damp_stable] = "frequency+damping"
        out[self.freq_stable & self.vector_stable & ~self.damp_stable] = "frequency+vector"
        out[self.stable] = "stable"
        out[~self.physical] = "not physical"
        return out

    def at_order(self, order: int) -> np.ndarray:
        """Row indices (int, ascending frequency) of the poles of one order.

        Parameters
        ----------
        order : int
        """
        rows = np.flatnonzero(self.order == order)
        if rows.size == 0 and order not in self.orders:
            raise ParameterError(f"order {order} is not in the diagram (orders {self.orders.min()}..{self.orders.max()})")
        return rows[np.argsort(self.frequency_hz[rows], kind="stable")]

    def to_frame(self) -> pd.DataFrame:
        """The table as a DataFrame (one row per pole; participation as ``participation_<j>``)."""
        columns = {
            "order": self.order,
            "frequency_hz": self.frequency_hz,
            "damping_ratio": self.damping_ratio,
            "pole_real_rad_per_s": self.pole.real,
            "pole_imag_rad_per_s": self.pole.imag,
            "physical": self.physical,
            "freq_stable": self.freq_stable,
            "damp_stable": self.damp_stable,
            "vector_stable": self.vector_stable,
            "stable": self.stable,
            "category": self.category,
        }
        for j, row in enumerate(self.participation):
            columns[f"participation_{j}"] = row
        return pd.DataFrame(columns)


def stabilization_diagram(poles: PolesByOrder, criteria: StabilityCriteria = StabilityCriteria()) -> StabilizationDiagram:
    """Label every pole of a :class:`PolesByOrder` against the poles of the previous computed order.

    Parameters
    ----------
    poles : PolesByOrder
        From :func:`modaltool.ident.plscf.plscf`. Each order is compared with the one before it
        in ``poles.orders`` (e.g. 4 with 2 when only even orders were computed).
    criteria : StabilityCriteria

    Returns
    -------
    StabilizationDiagram
    """
    n_ref = poles.participation[0].shape[0] if poles.participation else 1
    order = np.concatenate([np.full(p.size, n, dtype=int) for n, p in zip(poles.orders, poles.poles)])
    pole = np.concatenate(poles.poles) if poles.poles else np.zeros(0, complex)
    participation = np.concatenate(poles.participation, axis=1) if poles.poles else np.zeros((n_ref, 0), complex)
    frequency, damping = modal_from_poles(pole)
    lo, hi = poles.band_hz
    physical = (frequency >= lo) & (frequency <= hi) & (damping > 0) & (damping <= criteria.max_damping)
    n = order.size
    freq_stable = np.zeros(n, dtype=bool)
    damp_stable = np.zeros(n, dtype=bool)
    vector_stable = np.zeros(n, dtype=bool)
    paired = np.full(n, -1, dtype=int)
    for previous_order, current_order in zip(poles.orders[:-1], poles.orders[1:]):
        prev = np.flatnonzero((order == previous_order) & physical)
        cur = np.flatnonzero((order == current_order) & physical)
        if prev.size == 0 or cur.size == 0:
            continue
        df, dz, vmac, distance = pole_distance(
            frequency[cur], damping[cur], participation[:, cur],
            frequency[prev], damping[prev], participation[:, prev], criteria,
        )
        rows, cols = linear_sum_assignment(distance)
        here, there = cur[rows], prev[cols]
        paired[here] = there
        f_ok = df[rows, cols] <= criteria.frequency_tol
        freq_stable[here] = f_ok
        damp_stable[here] = f_ok & (dz[rows, cols] <= criteria.damping_tol)
        vector_stable[here] = f_ok & (vmac[rows, cols] >= criteria.vector_mac_tol)
    return StabilizationDiagram(
        order=order,
        pole=pole,
        frequency_hz=frequency,
        damping_ratio=damping,
        participation=participation,
        physical=physical,
        freq_stable=freq_stable,
        damp_stable=damp_stable,
        vector_stable=vector_stable,
        criteria=criteria,
        band_hz=poles.band_hz,
        paired=paired,
        computed_orders=np.asarray(poles.orders, dtype=int),
    )
