"""Eigenvalues of monic real matrix polynomials, warm-started from a neighbouring model order.

A stabilization diagram needs every root of ``det A(z)`` for every model order, where
``A(z) = sum_j alpha_j z^j`` is the ``l x l`` denominator of order ``n`` (``alpha_n = I``). The
textbook route, the eigenvalues of the ``nl x nl`` block companion matrix, costs ``O((nl)^3)``
per order and dominated the whole fit. The roots of order ``n`` are, to a few digits, the roots of
order ``n - 1`` plus ``l`` new ones, so the Ehrlich-Aberth iteration started there converges in a
handful of ``O(n (nl))`` sweeps. Each sweep takes a Newton step on ``det A`` at every root,
corrected by the repulsion of all other approximations, which keeps the approximations on
distinct roots.

The iteration is checked, not trusted: it must converge within a sweep budget, the roots must
reproduce the first two power sums of the companion matrix (``trace C`` and ``trace C^2``,
known from ``alpha_{n-1}`` and ``alpha_{n-2}``), stay distinct, and come in conjugate pairs. Any
failure falls back to the companion-matrix eigenvalues, so the result is never worse than LAPACK's.

References
----------
L. W. Ehrlich, "A modified Newton method for polynomials", Comm. ACM 10 (1967) 107-108.
O. Aberth, "Iteration methods for finding all zeros of a polynomial simultaneously",
Math. Comp. 27 (1973) 339-344.
D. A. Bini, V. Noferini, "Solving polynomial eigenvalue problems by means of the Ehrlich-Aberth
method", Linear Algebra Appl. 439 (2013) 1130-1149.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

__all__ = ["companion_eigenvalues", "matrix_polynomial_roots", "scaled_values"]

#: Companion sizes up to this are solved by LAPACK directly: there the eigenvalue problem is
#: cheaper than the per-sweep overhead of the iteration.
DIRECT_SIZE = 48

#: Sweep budget of the iteration; warm-started fits of measured FRFs need 8-17 sweeps.
MAX_SWEEPS = 40

#: Relative step below which a root is converged, and the tolerance of the post-checks.
STEP_TOLERANCE = 1e-12
CHECK_TOLERANCE = 1e-8


def _check_coefficients(coefficients: np.ndarray) -> np.ndarray:
    a = np.asarray(coefficients, dtype=float)
    if a.ndim != 3 or a.shape[1] != a.shape[2] or a.shape[0] < 2:
        raise ValueError(f"coefficients must have shape (n + 1, l, l) with n >= 1, got {a.shape}")
    if not np.array_equal(a[-1], np.eye(a.shape[1])):
        raise ValueError("the leading coefficient alpha_n must be the identity (monic polynomial)")
    return a


def companion_eigenvalues(coefficients: np.ndarray) -> np.ndarray:
    """All roots of ``det A(z)`` as eigenvalues of the block companion matrix (LAPACK).

    Parameters
    ----------
    coefficients : ndarray of float, shape (n + 1, l, l)
        ``alpha_0 .. alpha_n`` of ``A(z) = sum_j alpha_j z^j``, ``alpha_n = I``.

    Returns
    -------
    ndarray of complex, shape (n l,)
        Exact conjugate pairs; real roots have zero imaginary part.
    """
    a = _check_coefficients(coefficients)
    n, l = a.shape[0] - 1, a.shape[1]
    k = n * l
    companion = np.zeros((k, k))
    companion[:-l, l:] = np.eye(k - l)
    companion[-l:, :] = -np.concatenate(list(a[:-1]), axis=1)
    return scipy.linalg.eigvals(companion, overwrite_a=True, check_finite=False)


#: Cofactors of a row-major 3 x 3 matrix ``v`` (9 columns): ``cof[:, k] = v[:, a] v[:, b] - v[:, c] v[:, d]``
#: with ``(a, b, c, d)`` the k-th entries of these four index arrays.
_COFACTORS_3X3 = (
    np.array([4, 5, 3, 2, 0, 1, 1, 2, 0]), np.array([8, 6, 7, 7, 8, 6, 5, 3, 4]),
    np.array([5, 3, 4, 1, 2, 0, 2, 0, 1]), np.array([7, 8, 6, 8, 6, 7, 4, 5, 3]),
)


def _det_and_slope(value: np.ndarray, slope: np.ndarray, l: int) -> tuple[np.ndarray, np.ndarray]:
    """``det V`` and its derivative ``sum_ij cof(V)_ij V'_ij`` for row-major stacks (n_z, l * l).

    Cofactors in closed form for ``l <= 3`` (the usual reference counts); above, the derivative
    is the sum over rows ``i`` of ``det(V with row i replaced by row i of V')``.
    """
    if l == 1:
        return value[:, 0], slope[:, 0]
    if l == 2:
        cof = value[:, [3, 2, 1, 0]] * np.array([1.0, -1.0, -1.0, 1.0])
    elif l == 3:
        a, b, c, d = _COFACTORS_3X3
        cof = value[:, a] * value[:, b] - value[:, c] * value[:, d]
    else:
        square = value.reshape(-1, l, l)
        rows = np.repeat(square[:, None], l, axis=1)
        i = np.arange(l)
        rows[:, i, i, :] = slope.reshape(-1, l, l)[:, i, :]
        return np.linalg.det(square), np.linalg.det(rows).sum(axis=1)
    return (value[:, :l] * cof[:, :l]).sum(axis=1), (slope * cof).sum(axis=1)


class _Polynomial:
    """Coefficients of ``A`` and ``A'`` side by side, forward and reversed, prepared once."""

    def __init__(self, a: np.ndarray):
        n1, self.l, _ = a.shape
        self.n = n1 - 1
        flat = a.reshape(n1, -1).astype(complex)

        def with_derivative(c: np.ndarray) -> np.ndarray:
            # columns [A | A']: row j multiplies x^j; the derivative's row j is (j + 1) c_{j+1}
            both = np.zeros((n1, 2 * c.shape[1]), dtype=complex)
            both[:, : c.shape[1]] = c
            both[:-1, c.shape[1] :] = np.arange(1, n1)[:, None] * c[1:]
            return both

        self.forward = with_derivative(flat)
        self.reverse = with_derivative(flat[::-1])

    def _sums(self, x: np.ndarray, reverse: bool) -> np.ndarray:
        """``[A(x) | A'(x)]`` row-major, shape (n_x, 2 l^2); of the reversed polynomial if asked."""
        powers = np.empty((x.size, self.n + 1), dtype=complex)
        powers[:, 0] = 1.0
        powers[:, 1:] = x[:, None]
        powers = np.cumprod(powers, axis=1)  # x^0 .. x^n
        return powers @ (self.reverse if reverse else self.forward)

    def _parts(self, z: np.ndarray):
        """Yield ``(mask, reversed, x, [A | A'](x))`` for the points inside and outside the unit disc.

        Inside, ``A`` is summed in ``x = z``; outside, the reversed polynomial in ``x = 1 / z``,
        so that no power exceeds 1 in modulus.
        """
        inside = np.abs(z) <= 1.0
        for part, reverse in ((inside, False), (~inside, True)):
            if part.any():
                x = 1.0 / z[part] if reverse else z[part]
                yield part, reverse, x, self._sums(x, reverse)

    def newton_steps(self, z: np.ndarray) -> np.ndarray:
        """``det A(z) / (d/dz det A(z))`` at every ``z``, shape (n_z,)."""
        steps = np.empty(z.shape, dtype=complex)
        ll = self.l * self.l
        for part, reverse, x, both in self._parts(z):
            det, ddet = _det_and_slope(both[:, :ll], both[:, ll:], self.l)
            if reverse:
                # det A(z) = z^(nl) det Q(w): d ln det A / dz = nl / z - w^2 (det Q)' / det Q
                steps[part] = det / (self.l * self.n / z[part] * det - x**2 * ddet)
            else:
                steps[part] = det / ddet
        return steps

    def scaled_values(self, z: np.ndarray) -> np.ndarray:
        """``A(z)`` inside the unit disc, ``z^-n A(z)`` outside; shape (n_z, l, l)."""
        ll = self.l * self.l
        out = np.empty((z.size, ll), dtype=complex)
        for part, _, _, both in self._parts(z):
            out[part] = both[:, :ll]
        return out.reshape(-1, self.l, self.l)


def scaled_values(coefficients: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``A(z)``, divided by ``z^n`` outside the unit disc: the same null vectors, no overflow.

    Parameters
    ----------
    coefficients : ndarray of float, shape (n + 1, l, l)
        ``alpha_0 .. alpha_n`` of ``A(z) = sum_j alpha_j z^j``, ``alpha_n = I``.
    z : ndarray of complex, shape (n_z,)

    Returns
    -------
    ndarray of complex, shape (n_z, l, l)
        Summed without any power above 1 in modulus, so a root far outside the unit circle
        (a strongly unstable computational pole) does not overflow to inf.
    """
    return _Polynomial(_check_coefficients(coefficients)).scaled_values(np.asarray(z, dtype=complex).reshape(-1))


def _repulsion(z: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``sum_{j != i} 1 / (z_i - z_j)`` for ``i`` in ``idx``.

    Real arithmetic, and single precision after the double-precision differences: the term only
    corrects the Newton step, whose size sets the final accuracy, and this is the iteration's
    O(n^2) part (2x faster than in double, 3x faster than complex division).
    """
    dr = (z.real[idx, None] - z.real[None, :]).astype(np.float32)
    di = (z.imag[idx, None] - z.imag[None, :]).astype(np.float32)
    inverse = dr * dr + di * di
    inverse[np.arange(idx.size), idx] = np.inf
    np.divide(1.0, inverse, out=inverse)
    return (dr * inverse).sum(axis=1, dtype=float) - 1j * (di * inverse).sum(axis=1, dtype=float)


def _aberth(a: np.ndarray, start: np.ndarray) -> np.ndarray | None:
    """Ehrlich-Aberth iteration from ``start`` (n l,); None when it does not converge."""
    polynomial = _Polynomial(a)
    z = start.astype(complex)
    active = np.ones(z.size, dtype=bool)
    previous = np.full(z.size, np.inf)
    for _ in range(MAX_SWEEPS):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            return z
        # coinciding approximations or a singular point give inf/nan: caught below, then LAPACK
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            newton = polynomial.newton_steps(z[idx])
            step = newton / (1.0 - newton * _repulsion(z, idx))
        z[idx] -= step
        size = np.abs(step)
        scale = np.maximum(np.abs(z[idx]), 1e-8)
        # converged: a tiny step, or a small one that no longer shrinks (rounding floor reached)
        small = size <= STEP_TOLERANCE * scale
        stalled = (size <= 1e-9 * scale) & (size > 0.25 * previous[idx])
        previous[idx] = size
        active[idx] = ~(small | stalled)
        if not np.all(np.isfinite(z[idx])):
            return None
    return z if not active.any() else None


def _consistent(z: np.ndarray, a: np.ndarray) -> bool:
    """The roots reproduce trace C and trace C^2, are distinct and closed under conjugation."""
    if not np.all(np.isfinite(z)):
        return False
    size = np.abs(z)
    trace_c = -np.trace(a[-2])
    trace_c2 = np.trace(a[-2] @ a[-2]) - (2.0 * np.trace(a[-3]) if a.shape[0] > 2 else 0.0)
    if abs(z.sum() - trace_c) > CHECK_TOLERANCE * max(size.sum(), 1.0):
        return False
    if abs((z**2).sum() - trace_c2) > CHECK_TOLERANCE * max((size**2).sum(), 1.0):
        return False
    gap = np.abs(z[:, None] - z[None, :]) + np.diag(np.full(z.size, np.inf))
    if np.any(gap.min(axis=1) <= CHECK_TOLERANCE * np.maximum(size, 1e-8)):
        return False
    upper = z.imag > CHECK_TOLERANCE * size
    lower = z.imag < -CHECK_TOLERANCE * size
    return int(upper.sum()) == int(lower.sum())


def matrix_polynomial_roots(coefficients: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
    """All roots of ``det A(z)`` for a monic real matrix polynomial, warm-started when possible.

    Parameters
    ----------
    coefficients : ndarray of float, shape (n + 1, l, l)
        ``alpha_0 .. alpha_n`` of ``A(z) = sum_j alpha_j z^j``, ``alpha_n = I``.
    start : ndarray of complex, shape (m,), optional
        Approximate roots, e.g. the roots of the polynomial of the previous model order
        (``m <= n l``); the remaining ``n l - m`` start on a circle. Without it, or for small
        problems, the companion-matrix eigenvalues are returned.

    Returns
    -------
    ndarray of complex, shape (n l,)
        The roots in no particular order. Roots within ``1e-8 |z|`` of the real axis are
        returned real, so conjugate pairs and real roots are told apart as LAPACK does.
    """
    a = _check_coefficients(coefficients)
    n, l = a.shape[0] - 1, a.shape[1]
    total = n * l
    if start is None or total <= DIRECT_SIZE or np.size(start) > total:
        return companion_eigenvalues(a)
    start = np.asarray(start, dtype=complex).ravel()
    missing = total - start.size
    # new approximations on a circle inside the unit disc, rotated off the real axis so that
    # none starts on a root's conjugate or on the real line
    angles = 0.5 + 2.0 * np.pi * np.arange(missing) / max(missing, 1)
    z = _aberth(a, np.concatenate([start, 0.9 * np.exp(1j * angles)]))
    if z is None or not _consistent(z, a):
        return companion_eigenvalues(a)
    real = np.abs(z.imag) <= CHECK_TOLERANCE * np.abs(z)
    z[real] = z[real].real
    return z
