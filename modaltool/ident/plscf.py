"""Polyreference least-squares complex frequency-domain estimator (pLSCF, PolyMAX): poles per order.

The FRFs of output ``o`` are modelled as a right matrix fraction in the z-domain basis
``Omega_k = exp(j omega_k dt)``, ``dt = 1 / (2 f_high)`` with ``f_high`` the top of the band::

    H_o(omega_k) = B_o(Omega_k) A(Omega_k)^-1,
    B_o(Omega) = sum_j Omega^j beta_oj    (1 x n_references)
    A(Omega)   = sum_j Omega^j alpha_j    (n_references x n_references)

with real coefficients. The linearised error ``w_ok (B_o - H_o A)`` is minimised in least
squares; the numerator coefficients are eliminated, giving the reduced normal equations
``M = sum_o (T_o - S_o^T R_o^-1 S_o)`` for the denominator alone, solved with ``alpha_n = I``.
The roots of ``det A(z)`` come from the block companion matrix: ``lambda = ln(z) / dt`` and the
participation factor of each pole is the left null vector ``l`` of ``A(z)``, ``l^T A(z) = 0``.

References
----------
P. Guillaume, P. Verboven, S. Vanlanduit, H. Van der Auweraer, B. Peeters, "A poly-reference
implementation of the least-squares complex frequency-domain estimator", IMAC XXI, 2003.

B. Peeters, H. Van der Auweraer, P. Guillaume, J. Leuridan, "The PolyMAX frequency-domain method:
a new standard for modal parameter estimation?", Shock and Vibration 11 (2004) 395-409.

Implementation notes (why it is fast)
-------------------------------------
* ``R_o``, ``S_o`` and ``T_o`` are Toeplitz (block-Toeplitz) in the polynomial degree: every entry
  is ``Re sum_k c_k Omega_k^m`` for a lag ``m`` and per-line data ``c_k``. On an evenly spaced
  axis those sums over lags are a chirp-z transform of ``c``; ``T`` is summed over outputs before
  it is built, so the Jacobian is never formed.
* The normal equations are formed once at the highest order. The numerator basis of order ``n``
  is the leading subset of the highest-order basis, so with ``L = chol(R)`` the eliminated term of
  order ``n`` is the leading part of ``X_o = L^-1 S_o``:
  ``M_n = T_n - sum_{i <= n} sum_o x_oi^T x_oi`` (rows ``x_oi`` of ``X_o``, restricted to the
  order-``n`` columns), a running sum over ``i``.
* The roots of ``det A(z)`` of each order are found by an Ehrlich-Aberth iteration started from
  the roots of the order below (:mod:`.polyroots`), checked, with the companion-matrix eigenvalues
  as the fallback; the participation factors are the left null vectors of the small ``A(z)``
  matrices, found in one batched SVD.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import scipy.linalg
import scipy.linalg.blas
import scipy.fft
from threadpoolctl import threadpool_limits

from ..errors import DimensionError, IdentificationError, ParameterError
from ..frf import FRFSet
from .polyroots import matrix_polynomial_roots, scaled_values

__all__ = ["PolesByOrder", "plscf", "min_lines"]


@dataclass(frozen=True, eq=False)
class PolesByOrder:
    """Poles and participation factors of every model order computed by :func:`plscf`.

    Attributes
    ----------
    orders : ndarray of int, shape (n_orders,)
        Polynomial orders computed, ascending. Order ``n`` has ``n * n_references`` poles
        (conjugate pairs and real poles included) of which the upper-half-plane ones are kept.
    poles : tuple of ndarray of complex, each shape (n_poles_at_order,)
        Per order, the poles with ``Im > 0`` in rad/s, sorted by ``|pole|``. Unstable or real
        poles are not removed here (see :mod:`modaltool.ident.stabilization`).
    participation : tuple of ndarray of complex, each shape (n_references, n_poles_at_order)
        Per order, the participation factors (left null vector of ``A(z)``), unit Euclidean norm,
        largest component real and positive.
    band_hz : tuple of float
        ``(low, high)`` of the lines used, Hz.
    sampling_time_s : float
        ``dt = 1 / (2 high)`` of the z-domain basis, s.
    """

    orders: np.ndarray
    poles: tuple[np.ndarray, ...]
    participation: tuple[np.ndarray, ...]
    band_hz: tuple[float, float]
    sampling_time_s: float

    @property
    def n_references(self) -> int:
        return self.participation[0].shape[0] if self.participation else 0

    def at_order(self, order: int) -> tuple[np.ndarray, np.ndarray]:
        """Poles (n_p,) rad/s and participation factors (n_references, n_p) of one order."""
        hits = np.flatnonzero(self.orders == order)
        if hits.size == 0:
            raise ParameterError(f"order {order} was not computed (orders {self.orders.min()}..{self.orders.max()})")
        return self.poles[hits[0]], self.participation[hits[0]]


def min_lines(order: int, n_outputs: int, n_references: int) -> int:
    """Fewest frequency lines :func:`plscf` accepts for a model of polynomial order ``order``.

    Each line gives ``2 n_outputs`` real equations per reference column; the unknowns of one
    column are ``(order + 1) (n_outputs + n_references)``. At least twice as many equations as
    unknowns are required (and more than ``order + 1`` lines, so the numerator basis has rank).

    Parameters
    ----------
    order : int
        Polynomial order.
    n_outputs, n_references : int
        Sizes of the polyreference FRF matrix.
    """
    return int(np.ceil((order + 1) * (n_outputs + n_references) / n_outputs)) + 1


#: Outputs per block in _reduced_normal_equations: the per-output temporaries of a block (chirp-z
#: buffers, S, its transpose) stay at a few MB. Forming them for all outputs at once (tens of MB
#: each) cost more in fresh memory than the arithmetic.
_OUTPUT_BLOCK = 16


def _lag_sums(values: np.ndarray, theta: np.ndarray, max_lag: int) -> np.ndarray:
    """``sum_k values[..., k] exp(j m theta_k)`` for every lag ``m = -max_lag..max_lag``.

    Parameters
    ----------
    values : ndarray of complex, shape (..., n_lines)
    theta : ndarray of float, shape (n_lines,)
        ``omega_k dt``, radians.
    max_lag : int

    Returns
    -------
    ndarray of complex, shape (..., n_lags), lag ascending.
    """
    first = -max_lag
    lags = np.arange(first, max_lag + 1)
    step = np.diff(theta)
    if np.allclose(step, step[0], rtol=1e-9, atol=0):
        delta = (theta[-1] - theta[0]) / (theta.size - 1)
        # sum_k c_k exp(j m k delta) for every lag m is a chirp-z transform, by Bluestein's
        # identity m k = (m^2 + k^2 - (m - k)^2) / 2 one FFT convolution with the chirp
        # exp(-j delta q^2 / 2) over q = m - k (scipy.fft only: scipy.signal costs 0.5-0.8 s to import)
        n, k = theta.size, np.arange(theta.size)
        size = scipy.fft.next_fast_len(n + lags.size - 1)
        q = np.arange(first - (n - 1), max_lag + 1)
        chirp = scipy.fft.fft(np.exp(-0.5j * delta * q.astype(float) ** 2), n=size)
        spectrum = scipy.fft.fft(values * np.exp(0.5j * delta * k.astype(float) ** 2), n=size, axis=-1)
        sums = scipy.fft.ifft(spectrum * chirp, axis=-1)[..., n - 1 : n - 1 + lags.size]
        return sums * np.exp(0.5j * delta * lags.astype(float) ** 2 + 1j * lags * theta[0])
    # uneven axis: evaluate the basis directly (one matrix product, slower)
    return values @ np.exp(1j * np.outer(theta, lags))


def _toeplitz_index(n: int) -> np.ndarray:
    """Lag ``j - i`` of entry ``(i, j)``, shifted by ``n`` to index a ``-n..n`` lag array."""
    i = np.arange(n + 1)
    return i[None, :] - i[:, None] + n


def _weights(weighting: "str | np.ndarray", frf: FRFSet, keep: np.ndarray) -> np.ndarray:
    """Squared weights ``|w|^2`` in the band, shape (1, n_lines) or (n_outputs, n_lines), max 1.

    A zero weight removes a line (or, per output, a whole output) from the fit.
    """
    n_outputs, n_frequencies = frf.n_outputs, frf.n_frequencies
    f_lo, f_hi = frf.frequency_hz[keep][[0, -1]]
    if isinstance(weighting, str):
        if weighting != "unity":
            raise ParameterError(f"weighting {weighting!r} unknown: use 'unity' or an array of weights")
        return np.ones((1, int(keep.sum())))
    w = np.asarray(weighting)
    if w.ndim == 1:
        w = w[None, :]
    if w.ndim != 2 or w.shape[1] != n_frequencies or w.shape[0] not in (1, n_outputs):
        raise DimensionError(
            f"weighting shape {np.shape(weighting)} must be ({n_frequencies},) or ({n_outputs}, {n_frequencies})"
        )
    if np.iscomplexobj(w) or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise DimensionError("weighting must be real, finite and >= 0 (e.g. 1 / standard deviation)")
    v = np.abs(w[:, keep].astype(float)) ** 2
    if not v.any():
        raise DimensionError(f"weighting is zero on every line of the band {f_lo:g}-{f_hi:g} Hz")
    return v / v.max()


def _select_band(frf: FRFSet, band_hz: tuple[float, float] | None) -> tuple[np.ndarray, float, float]:
    f = frf.frequency_hz
    if band_hz is None:
        lo, hi = float(f[0]), float(f[-1])
    else:
        lo, hi = (float(b) for b in band_hz)
        if not lo < hi:
            raise DimensionError(f"band {lo:g}:{hi:g} Hz: the low edge must be below the high edge")
        tol = 1e-6 * (f[-1] - f[0])
        if lo < f[0] - tol or hi > f[-1] + tol:
            raise DimensionError(f"band {lo:g}:{hi:g} Hz lies outside the data ({f[0]:g}-{f[-1]:g} Hz)")
    keep = (f >= lo) & (f <= hi)
    if keep.sum() < 2 or f[keep][-1] <= 0:
        raise DimensionError(f"band {lo:g}:{hi:g} Hz holds {int(keep.sum())} lines above 0 Hz; need at least 2")
    return keep, float(f[keep][0]), float(f[keep][-1])


def _orders(max_order: int, orders: Sequence[int] | None) -> np.ndarray:
    if int(max_order) != max_order or max_order < 1:
        raise ParameterError(f"max_order must be an integer >= 1, got {max_order!r}")
    if orders is None:
        return np.arange(1, int(max_order) + 1)
    out = np.unique(np.asarray(orders, dtype=int))
    if out.size == 0 or out[0] < 1 or out[-1] > max_order:
        raise ParameterError(f"orders {list(np.asarray(orders).tolist())} must lie in 1..max_order={max_order}")
    return out


#: A numerator basis function whose part orthogonal to the lower-degree ones has a relative squared
#: norm below this is numerically in their span: it is left out of the numerator (see _nested_cholesky).
PIVOT_TOLERANCE = 1e-10


def _nested_cholesky(r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cholesky factors of Gram matrices that skip numerically dependent basis functions.

    On a band that does not start near 0 Hz the functions ``Omega^j`` restricted to the band become
    nearly dependent at high degree, and plain Cholesky fails. A column whose pivot (squared norm
    of its part orthogonal to the columns before it) is below ``PIVOT_TOLERANCE`` times its own
    squared norm adds nothing to the numerator space and is skipped: its row and column of ``L``
    are those of the identity and its rows of ``S`` are zeroed, so ``L^-1 S`` gives it a zero row.
    Skipping depends only on earlier columns, so the factor of a lower order is still the leading
    block of the factor of the highest order.

    Parameters
    ----------
    r : ndarray of float, shape (n_batch, n_basis, n_basis)
        Symmetric positive semi-definite Gram matrices.

    Returns
    -------
    chol : ndarray of float, shape (n_batch, n_basis, n_basis)
        Lower triangular, invertible.
    kept : ndarray of bool, shape (n_batch, n_basis)
    """
    a = np.array(r, dtype=float)
    n_batch, n_basis, _ = a.shape
    scale = np.diagonal(r, axis1=1, axis2=2).copy()
    chol = np.zeros_like(a)
    kept = np.zeros((n_batch, n_basis), dtype=bool)
    for j in range(n_basis):
        pivot = a[:, j, j]
        ok = pivot > PIVOT_TOLERANCE * scale[:, j]
        column = np.where(ok[:, None], a[:, j:, j] / np.sqrt(np.where(ok, pivot, 1.0))[:, None], 0.0)
        chol[:, j:, j] = column
        a[:, j:, j:] -= column[:, :, None] * column[:, None, :]
        kept[:, j] = ok
    chol[~kept] = 0.0  # rows of skipped functions: identity rows, so their x rows stay zero
    skipped_batch, skipped_index = np.nonzero(~kept)
    chol[skipped_batch, skipped_index, skipped_index] = 1.0
    return chol, kept


def _reduced_normal_equations(h: np.ndarray, v: np.ndarray, theta: np.ndarray, n: int):
    """Yield ``(order, M_order)`` for orders ``0..n`` from matrices formed once at order ``n``.

    Parameters
    ----------
    h : ndarray of complex, shape (n_outputs, n_references, n_lines)
        FRFs in the band (a view is fine: it is read block by block, never copied whole).
    v : ndarray of float, shape (1 or n_outputs, n_lines)
        Squared weights (any overall scale).
    theta : ndarray of float, shape (n_lines,)
        ``omega_k dt``, radians.
    n : int
        Highest polynomial order.

    Yields
    ------
    order : int
    m : ndarray of float, shape ((order + 1) n_references, (order + 1) n_references)
        Columns ordered degree-major, reference-minor (``j n_references + r``).
    """
    n_out, n_ref, _ = h.shape
    cols = (n + 1) * n_ref
    lag = _toeplitz_index(n)
    # R_o[i, j] = Re sum_k v_ok Omega_k^(j - i)  (one R for all outputs unless weights differ)
    r = _lag_sums(v.astype(complex), theta, n).real[:, lag]  # (1|n_out, n+1, n+1)
    chol, kept = _nested_cholesky(r)
    shared = chol.shape[0] == 1  # one R for all outputs (unity or common weights)
    x = np.empty((n + 1, n_out, cols))
    per_line = np.zeros((h.shape[2], n_ref, n_ref), dtype=complex)
    for start in range(0, n_out, _OUTPUT_BLOCK):
        block = slice(start, min(start + _OUTPUT_BLOCK, n_out))
        b = block.stop - block.start
        vb = v if shared else v[block]
        vh = vb[:, None, :] * h[block]
        # T[i nr + r, j nr + s] = Re sum_o sum_k v_ok conj(H_okr) H_oks Omega_k^(j - i): the
        # per-line (n_ref x n_ref) products are summed over outputs before any lag sum
        per_line += vh.transpose(2, 1, 0).conj() @ h[block].transpose(2, 0, 1)
        # S_o[i, j nr + r] = -Re sum_k v_ok H_okr Omega_k^(j - i)
        sb = -_lag_sums(vh, theta, n).real[:, :, lag]  # (b, nr, n+1, n+1)
        sb = sb.transpose(0, 2, 3, 1).reshape(b, n + 1, cols)  # a fresh array: zeroed in place
        sb[~np.broadcast_to(kept if shared else kept[block], (b, n + 1))] = 0.0
        if shared:
            xb = scipy.linalg.solve_triangular(chol[0], sb.transpose(1, 0, 2).reshape(n + 1, -1), lower=True)
            x[:, block] = xb.reshape(n + 1, b, cols)
        else:
            x[:, block] = scipy.linalg.solve_triangular(chol[block], sb, lower=True).transpose(1, 0, 2)
    t = _lag_sums(per_line.transpose(1, 2, 0), theta, n).real[:, :, lag]
    t = t.transpose(2, 0, 3, 1).reshape(cols, cols)
    # running sum of x_i^T x_i, upper triangle only (BLAS syrk: a quarter of the time of a matmul)
    eliminated = np.zeros_like(t, order="F")
    for i in range(n + 1):
        eliminated = scipy.linalg.blas.dsyrk(1.0, x[i], beta=1.0, c=eliminated, trans=1, lower=0, overwrite_c=1)
        k = (i + 1) * n_ref
        m = np.triu(t[:k, :k] - eliminated[:k, :k])
        yield i, m + np.triu(m, 1).T


def _poles_of(
    m: np.ndarray, order: int, n_ref: int, dt: float, start: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Upper-half-plane poles (rad/s), unit participation factors and all roots ``z`` of one order.

    ``start`` holds the roots of a lower order, the warm start of :mod:`.polyroots`.
    """
    k = order * n_ref
    try:
        # M is a Schur complement of a Gram matrix: positive definite unless (nearly) singular
        low = -scipy.linalg.cho_solve(scipy.linalg.cho_factor(m[:k, :k], check_finite=False), m[:k, k:])
    except np.linalg.LinAlgError:
        try:
            low = -np.linalg.solve(m[:k, :k], m[:k, k:])
        except np.linalg.LinAlgError:
            raise IdentificationError(f"the reduced normal equations of order {order} are singular") from None
    alpha = np.concatenate([low, np.eye(n_ref)]).reshape(order + 1, n_ref, n_ref)
    roots = matrix_polynomial_roots(alpha, start)
    z = roots[(roots.imag > 0) & (roots != 0)]
    poles = np.log(z) / dt
    order_idx = np.argsort(np.abs(poles))
    poles, z = poles[order_idx], z[order_idx]
    if n_ref == 1:
        return poles, np.ones((1, poles.size), dtype=complex), roots
    # H = B A^-1 has the residue B v u^T / c at a pole, with A v = 0 and u^T A = 0: the reference
    # side of the residue, the participation factor, is the left null vector u of A(z)
    u, _, _ = np.linalg.svd(scaled_values(alpha, z))
    participation = u[:, :, -1].conj().T  # (n_ref, n_p)
    big = participation[np.argmax(np.abs(participation), axis=0), np.arange(z.size)]
    return poles, participation * (np.abs(big) / big)[None, :], roots


def plscf(
    frf: FRFSet,
    max_order: int,
    band_hz: tuple[float, float] | None = None,
    weighting: "str | np.ndarray" = "unity",
    orders: Sequence[int] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> PolesByOrder:
    """Poles and participation factors of every model order by polyreference LSCF (PolyMAX).

    With one reference this is the classical LSCF (scalar common denominator).

    Parameters
    ----------
    frf : FRFSet
        FRFs in polyreference orientation: its references are the polyreference dimension. For
        a roving-hammer test (fixed accelerometers, moving hammer) pass ``frf.transposed()`` so
        that the fixed sensors are the references. Any FRF type; the poles do not depend on it.
        Not modified.
    max_order : int
        Highest polynomial order (>= 1); order ``n`` has ``n n_references`` poles in all.
    band_hz : tuple of float, optional
        ``(low, high)`` in Hz; the lines with ``low <= f <= high`` are fitted. Default: all lines.
    weighting : 'unity' or ndarray of float, shape (n_frequencies,) or (n_outputs, n_frequencies)
        Weight of the equation error on each line (per output), on the full frequency axis of
        ``frf``: e.g. the inverse standard deviation of the FRF estimate. ``'unity'``: all 1.
    orders : sequence of int, optional
        Orders to return (each in ``1..max_order``); default every order ``1..max_order``.
        The normal equations are formed at the highest order whatever the list, so asking for
        fewer orders saves only root finding (each order starts from the roots of the previous
        order computed).
    progress : callable, optional
        Called as ``progress(done, total)`` after each order's poles (for a progress bar).

    Returns
    -------
    PolesByOrder

    Raises
    ------
    ParameterError
        ``max_order < 1``, orders out of range, unknown weighting name.
    DimensionError
        Band outside the data or without lines, weighting of the wrong shape or sign.
    IdentificationError
        Too few lines for the order (see :func:`min_lines`) or singular normal equations.
    """
    order_list = _orders(max_order, orders)
    n = int(order_list[-1])
    keep, lo, hi = _select_band(frf, band_hz)
    n_out, n_ref = frf.n_outputs, frf.n_references
    n_lines = int(keep.sum())
    need = min_lines(n, n_out, n_ref)
    if n_lines < need:
        raise IdentificationError(
            f"band {lo:g}-{hi:g} Hz has {n_lines} lines; order {n} with {n_out} outputs and "
            f"{n_ref} references needs at least {need}: lower the order or widen the band"
        )
    v = _weights(weighting, frf, keep)
    lines = np.flatnonzero(keep)
    h = frf.frf[:, :, lines[0] : lines[-1] + 1]  # the band is contiguous: a view, not a copy
    power = sum(float(np.vdot(row, row).real) for row in h.reshape(-1, n_lines))
    if power == 0:
        raise IdentificationError(f"the FRFs are zero everywhere in the band {lo:g}-{hi:g} Hz")
    # conditioning only: scaling the FRFs by 1 / rms, equivalently the weights by 1 / rms^2,
    # scales M uniformly and changes neither poles nor participation
    v = v * (h.size / power)
    dt = 1.0 / (2.0 * hi)
    theta = 2 * np.pi * frf.frequency_hz[keep] * dt
    wanted = set(order_list.tolist())
    poles, participation = [], []
    roots = None
    # many small dense problems: BLAS threads only add contention (10x slower measured with two
    # OpenBLAS threads on a shared 2-core machine), so the whole estimate runs on one; Python
    # threads over the orders were tried too and gave nothing (the LAPACK calls serialise)
    with threadpool_limits(limits=1, user_api="blas"):
        for order, m in _reduced_normal_equations(h, v, theta, n):
            if order in wanted:
                p, l, roots = _poles_of(m, order, n_ref, dt, roots)
                poles.append(p)
                participation.append(l)
                if progress is not None:
                    progress(len(poles), len(order_list))
    return PolesByOrder(
        orders=order_list,
        poles=tuple(poles),
        participation=tuple(participation),
        band_hz=(lo, hi),
        sampling_time_s=dt,
    )
