"""Choosing the physical poles from a stabilization diagram: automatic, near given frequencies, at one order.

All three selections share one clustering of the stable poles across orders:

1. Only poles labelled ``stable`` (physical and stable in frequency, damping and participation
   vector) take part.
2. Orders are visited from the lowest up. The poles of an order are assigned one-to-one to the
   existing clusters (:func:`scipy.optimize.linear_sum_assignment` on the combined distance of
   :func:`~modaltool.ident.stabilization.pole_distance` to each cluster's median frequency and
   damping and its latest participation vector); a pole may join a cluster only when it lies
   within the diagram's frequency and damping tolerances and vector-MAC threshold of it. A
   cluster therefore holds at most one pole per order; a pole that joins none starts a cluster.
   Two modes 1 Hz apart with different participation vectors (a doublet seen by two references)
   end in two clusters because the vector MAC keeps them apart.
   Clusters of one mode split by a duplicate pole at some order are then joined (their median
   poles within the tolerances and no order in common).
3. The *support* of a cluster is its number of members (orders in which the mode was stable).
4. Its representative is the member closest (in the complex plane, rad/s) to the cluster's
   median pole (median real part + j median imaginary part), so a few badly converged orders
   do not set the result.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..errors import IdentificationError, ParameterError
from .stabilization import StabilizationDiagram, pole_distance

__all__ = ["SelectedPoles", "select_automatic", "select_near", "select_at_order", "cluster_stable_poles"]


@dataclass(frozen=True, eq=False)
class SelectedPoles:
    """The chosen poles, one per mode.

    Attributes
    ----------
    poles : ndarray of complex, shape (n_modes,)
        rad/s, upper half plane, ascending frequency.
    participation : ndarray of complex, shape (n_references, n_modes)
    frequency_hz : ndarray of float, shape (n_modes,)
        Undamped natural frequency, Hz.
    damping_ratio : ndarray of float, shape (n_modes,)
    support : ndarray of int, shape (n_modes,)
        Number of orders in which the mode was stable (members of its cluster).
    spread_frequency, spread_damping : ndarray of float, shape (n_modes,)
        Relative scatter (standard deviation / median) of frequency and damping in the cluster.
    index : ndarray of int, shape (n_modes,)
        Row of each chosen pole in the stabilization diagram.
    method : str
        ``'automatic'``, ``'near'`` or ``'order'``.
    """

    poles: np.ndarray
    participation: np.ndarray
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    support: np.ndarray
    spread_frequency: np.ndarray
    spread_damping: np.ndarray
    index: np.ndarray
    method: str

    @property
    def n_modes(self) -> int:
        return self.poles.size

    def table(self) -> list[dict]:
        """One JSON-ready row per mode (``frequency_hz``, ``damping_ratio``, ``support`` ...)."""
        return [
            {
                "mode": r + 1,
                "frequency_hz": float(self.frequency_hz[r]),
                "damping_ratio": float(self.damping_ratio[r]),
                "support": int(self.support[r]),
                "spread_frequency": float(self.spread_frequency[r]),
                "spread_damping": float(self.spread_damping[r]),
                "order_row": int(self.index[r]),
            }
            for r in range(self.n_modes)
        ]


def cluster_stable_poles(diagram: StabilizationDiagram) -> tuple[np.ndarray, ...]:
    """Group the stable poles of a diagram into clusters, at most one pole per order each.

    See the module docstring for the rule.

    Parameters
    ----------
    diagram : StabilizationDiagram

    Returns
    -------
    tuple of ndarray of int
        Per cluster, the diagram rows of its members, by ascending order.
    """
    criteria = diagram.criteria
    stable = diagram.stable
    members: list[list[int]] = []
    # Each cluster's frequencies and dampings kept sorted, so that its medians cost O(1)
    # (np.median per cluster growth dominated the clustering time).
    freq_sorted: list[list[float]] = []
    damp_sorted: list[list[float]] = []
    for order in diagram.orders:
        rows = np.flatnonzero((diagram.order == order) & stable)
        if rows.size == 0:
            continue
        assigned = np.zeros(rows.size, dtype=bool)
        if members:
            last = np.array([m[-1] for m in members])
            df, dz, vmac, distance = pole_distance(
                diagram.frequency_hz[rows], diagram.damping_ratio[rows], diagram.participation[:, rows],
                np.array([_sorted_median(v) for v in freq_sorted]), np.array([_sorted_median(v) for v in damp_sorted]),
                diagram.participation[:, last], criteria,
            )
            eligible = (df <= criteria.frequency_tol) & (dz <= criteria.damping_tol) & (vmac >= criteria.vector_mac_tol)
            cost = np.where(eligible, distance, 1e6)
            for i, c in zip(*linear_sum_assignment(cost)):
                if eligible[i, c]:
                    members[c].append(int(rows[i]))
                    bisect.insort(freq_sorted[c], float(diagram.frequency_hz[rows[i]]))
                    bisect.insort(damp_sorted[c], float(diagram.damping_ratio[rows[i]]))
                    assigned[i] = True
        for row in rows[~assigned]:
            members.append([int(row)])
            freq_sorted.append([float(diagram.frequency_hz[row])])
            damp_sorted.append([float(diagram.damping_ratio[row])])
    return _merge_split_clusters(diagram, [np.array(m, dtype=int) for m in members])


def _sorted_median(values: list[float]) -> float:
    """Median of an ascending list (as np.median)."""
    half = len(values) // 2
    return values[half] if len(values) % 2 else 0.5 * (values[half - 1] + values[half])


def _merge_split_clusters(diagram: StabilizationDiagram, clusters: list[np.ndarray]) -> tuple[np.ndarray, ...]:
    """Join clusters of one mode that a duplicate pole at some order split in two.

    Two clusters merge when their median poles are within the tolerances of each other (and the
    participation MAC of their representatives passes) and they never hold a pole of the same
    order; the closest such pair first, until none is left.
    """
    criteria = diagram.criteria
    while len(clusters) > 1:
        f, z = _cluster_medians(clusters, diagram.frequency_hz, diagram.damping_ratio)
        part = diagram.participation[:, _representatives(diagram, clusters)]
        df, dz, vmac, distance = pole_distance(f, z, part, f, z, part, criteria)
        holds = np.zeros((len(clusters), int(diagram.orders.max()) + 1), dtype=np.float32)
        for k, c in enumerate(clusters):
            holds[k, diagram.order[c]] = 1.0
        disjoint = (holds @ holds.T) == 0  # no order in common
        eligible = (df <= criteria.frequency_tol) & (dz <= criteria.damping_tol) & (vmac >= criteria.vector_mac_tol)
        eligible &= disjoint & ~np.eye(len(clusters), dtype=bool)
        if not eligible.any():
            break
        i, j = np.unravel_index(np.argmin(np.where(eligible, distance, np.inf)), distance.shape)
        joined = np.concatenate([clusters[i], clusters[j]])
        joined = joined[np.argsort(diagram.order[joined], kind="stable")]
        clusters = [c for k, c in enumerate(clusters) if k not in (i, j)] + [joined]
    return tuple(clusters)


def _cluster_medians(clusters: Sequence[np.ndarray], *values: np.ndarray) -> list[np.ndarray]:
    """Per cluster, the median of each per-row value array: one (n_clusters,) array per input."""
    width = max(c.size for c in clusters)
    padded = np.full((len(values), len(clusters), width), np.nan)
    for k, c in enumerate(clusters):
        padded[:, k, : c.size] = [v[c] for v in values]
    return list(np.nanmedian(padded, axis=2))


def _representatives(diagram: StabilizationDiagram, clusters: Sequence[np.ndarray]) -> np.ndarray:
    """Per cluster, the row of the member closest in the complex plane to the cluster's median pole."""
    if not clusters:
        return np.zeros(0, dtype=int)
    real, imag = _cluster_medians(clusters, diagram.pole.real, diagram.pole.imag)
    return np.array([int(c[np.argmin(np.abs(diagram.pole[c] - centre))]) for c, centre in zip(clusters, real + 1j * imag)])


def _selected(diagram: StabilizationDiagram, clusters: Sequence[np.ndarray], rows: Sequence[int], method: str) -> SelectedPoles:
    """Build the result for the chosen rows (one per cluster given), ascending frequency."""
    rows = np.asarray(rows, dtype=int)
    order = np.argsort(diagram.frequency_hz[rows], kind="stable")
    rows = rows[order]
    clusters = [clusters[i] for i in order]

    def spread(values: np.ndarray) -> float:
        return float(np.std(values) / np.median(values))

    return SelectedPoles(
        poles=diagram.pole[rows],
        participation=diagram.participation[:, rows],
        frequency_hz=diagram.frequency_hz[rows],
        damping_ratio=diagram.damping_ratio[rows],
        support=np.array([c.size for c in clusters], dtype=int),
        spread_frequency=np.array([spread(diagram.frequency_hz[c]) for c in clusters]),
        spread_damping=np.array([spread(diagram.damping_ratio[c]) for c in clusters]),
        index=rows,
        method=method,
    )


def _needed(diagram: StabilizationDiagram, min_support: float) -> int:
    if not 0.0 < min_support <= 1.0:
        raise ParameterError(f"min_support must lie in (0, 1], got {min_support!r}")
    return max(1, int(np.ceil(min_support * diagram.orders.size)))


def _supported_clusters(diagram: StabilizationDiagram, min_support: float) -> list[np.ndarray]:
    need = _needed(diagram, min_support)
    return [c for c in cluster_stable_poles(diagram) if c.size >= need]


def select_automatic(diagram: StabilizationDiagram, min_support: float = 0.3) -> SelectedPoles:
    """The physical modes of a diagram, chosen without user input.

    Clusters of stable poles (see the module docstring) that were stable in at least
    ``min_support`` of the computed orders are kept; each gives its representative pole.

    Parameters
    ----------
    diagram : StabilizationDiagram
    min_support : float
        Fraction (0..1] of the diagram's orders a cluster must be stable in (0.3 with orders
        1..40: 12 orders).

    Returns
    -------
    SelectedPoles

    Raises
    ------
    ParameterError
        ``min_support`` outside (0, 1].
    IdentificationError
        No cluster persists long enough (the message gives the best support found).
    """
    need = _needed(diagram, min_support)
    clusters = cluster_stable_poles(diagram)
    kept = [c for c in clusters if c.size >= need]
    if not kept:
        best = max((c.size for c in clusters), default=0)
        raise IdentificationError(
            f"no mode is stable in {need} of the {diagram.orders.size} orders "
            f"(min_support={min_support:g}); the best-supported stable pole persists over {best}: "
            "raise the order or loosen the criteria"
        )
    return _selected(diagram, kept, _representatives(diagram, kept), "automatic")


def select_near(
    diagram: StabilizationDiagram,
    frequencies_hz: Sequence[float],
    tolerance: float = 0.02,
    min_support: float = 0.1,
) -> SelectedPoles:
    """For each target frequency, the stable mode closest to it (a different one per target).

    The candidates are the clusters of stable poles (module docstring) stable in at least
    ``min_support`` of the orders, each standing for its representative pole; targets and
    clusters are paired one-to-one by least total relative frequency distance, so two targets
    never share a pole, and a noise pole stable at one or two orders is never picked.

    Parameters
    ----------
    diagram : StabilizationDiagram
    frequencies_hz : sequence of float
        Target natural frequencies, Hz (``--freqs 1904,2414``).
    tolerance : float
        Largest relative distance between a target and its pole (0.02 = 2 %).
    min_support : float
        Fraction (0..1] of the diagram's orders a candidate must be stable in.

    Returns
    -------
    SelectedPoles
        Ascending frequency (not in the order of the targets).

    Raises
    ------
    ParameterError
        No targets, a target <= 0 Hz, a tolerance <= 0 or ``min_support`` outside (0, 1].
    IdentificationError
        A target without its own stable pole within ``tolerance``; the message names it.
    """
    targets = np.asarray(frequencies_hz, dtype=float).reshape(-1)
    if targets.size == 0 or np.any(~np.isfinite(targets)) or np.any(targets <= 0):
        raise ParameterError(f"target frequencies must be positive Hz values, got {targets.tolist()}")
    if not tolerance > 0:
        raise ParameterError(f"tolerance must be > 0, got {tolerance!r}")
    clusters = _supported_clusters(diagram, min_support)
    reps = _representatives(diagram, clusters)
    if reps.size == 0:
        raise IdentificationError(f"no stable pole persists in the diagram to match {_hz_list(targets)}")
    f = diagram.frequency_hz[reps]
    relative = np.abs(f[None, :] - targets[:, None]) / targets[:, None]
    within = relative <= tolerance
    # prefer any within-tolerance pairing over none, then the smallest distances
    cost = np.where(within, relative, 1e3 + relative)
    rows, cols = linear_sum_assignment(cost)
    matched = np.zeros(targets.size, dtype=bool)
    matched[rows] = within[rows, cols]
    if not matched.all():
        t = targets[~matched][0]
        nearest = f[np.argmin(np.abs(f - t))]
        raise IdentificationError(
            f"no stable pole of its own within {tolerance:.1%} of {t:g} Hz (nearest stable mode "
            f"{nearest:.1f} Hz; targets {_hz_list(targets)})"
        )
    order = np.argsort(rows)
    rows, cols = rows[order], cols[order]
    return _selected(diagram, [clusters[c] for c in cols], reps[cols], "near")


def select_at_order(diagram: StabilizationDiagram, order: int) -> SelectedPoles:
    """The stable poles of one model order (``--order N``).

    Parameters
    ----------
    diagram : StabilizationDiagram
    order : int
        A computed order.

    Returns
    -------
    SelectedPoles
        ``support`` and spreads are those of each pole's cluster across orders.

    Raises
    ------
    ParameterError
        ``order`` not in the diagram.
    IdentificationError
        No stable pole at that order.
    """
    rows = diagram.at_order(order)
    rows = rows[diagram.stable[rows]]
    if rows.size == 0:
        raise IdentificationError(f"no stable pole at order {order}: choose another order")
    clusters = cluster_stable_poles(diagram)
    owner = {int(r): c for c in clusters for r in c}
    return _selected(diagram, [owner[int(r)] for r in rows], rows, "order")


def _hz_list(values: np.ndarray) -> str:
    return ", ".join(f"{v:g}" for v in values) + " Hz"
