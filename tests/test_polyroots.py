"""Roots of monic matrix polynomials: the warm-started iteration against the companion eigenvalues."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

from modaltool.ident import polyroots
from modaltool.ident.polyroots import companion_eigenvalues, matrix_polynomial_roots


def monic(rng, n, l, scale=0.3):
    a = rng.standard_normal((n + 1, l, l)) * scale
    a[-1] = np.eye(l)
    return a


def matched_error(got, want):
    """Largest relative distance between the two root sets after optimal pairing."""
    cost = np.abs(got[:, None] - want[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(np.max(cost[rows, cols] / np.maximum(np.abs(want[cols]), 1.0)))


class TestMatrixPolynomialRoots:
    def test_companion_eigenvalues_are_roots_of_the_determinant(self):
        a = monic(np.random.default_rng(0), 6, 2)
        z = companion_eigenvalues(a)
        assert z.shape == (12,)
        for root in z:
            value = sum(c * root**j for j, c in enumerate(a))
            # |det| tiny against the product of the singular values of A(z)
            s = np.linalg.svd(value, compute_uv=False)
            assert s[-1] < 1e-10 * s[0]

    @pytest.mark.parametrize("l", [1, 2, 3, 4, 5])
    def test_determinant_and_its_derivative(self, l):
        # d/dt det(V + t V') = det(V) trace(V^-1 V') (Jacobi's formula), for every closed form
        rng = np.random.default_rng(10 + l)
        v = rng.standard_normal((6, l, l)) + 1j * rng.standard_normal((6, l, l))
        dv = rng.standard_normal((6, l, l)) + 1j * rng.standard_normal((6, l, l))
        det, slope = polyroots._det_and_slope(v.reshape(6, -1), dv.reshape(6, -1), l)
        want = np.linalg.det(v)
        np.testing.assert_allclose(det, want, rtol=1e-12)
        np.testing.assert_allclose(slope, want * np.trace(np.linalg.solve(v, dv), axis1=1, axis2=2), rtol=1e-10)

    @pytest.mark.parametrize("l", [1, 2, 3, 4])
    def test_warm_start_from_the_lower_order_matches_lapack(self, l, count_fallbacks):
        # the situation of a stabilization diagram: the order-n polynomial extends order n - 1
        # by perturbing its coefficients a little and adding one more degree
        rng = np.random.default_rng(l)
        n = 64 // l + 2
        low = monic(rng, n - 1, l)
        high = np.concatenate([low[:-1] + 1e-3 * rng.standard_normal(low[:-1].shape), 0.3 * rng.standard_normal((1, l, l)), np.eye(l)[None]])
        start = companion_eigenvalues(low)
        count_fallbacks.clear()
        z = matrix_polynomial_roots(high, start)
        assert count_fallbacks == [], "the iteration fell back to LAPACK"
        assert z.shape == (n * l,)
        assert matched_error(z, companion_eigenvalues(high)) < 1e-9

    def test_pairs_are_conjugate_and_real_roots_real(self):
        rng = np.random.default_rng(5)
        low = monic(rng, 19, 3)
        high = np.concatenate([low[:-1], 0.2 * rng.standard_normal((1, 3, 3)), np.eye(3)[None]])
        z = matrix_polynomial_roots(high, companion_eigenvalues(low))
        upper = np.sort_complex(z[z.imag > 0])
        lower = np.sort_complex(np.conj(z[z.imag < 0]))
        assert upper.size == lower.size
        assert np.allclose(upper, lower, rtol=1e-9)
        want_real = np.sum(companion_eigenvalues(high).imag == 0)
        assert np.sum(z.imag == 0) == want_real

    def test_cold_or_small_problems_use_lapack(self, count_fallbacks):
        rng = np.random.default_rng(2)
        a = monic(rng, 30, 2)
        matrix_polynomial_roots(a)  # no start
        matrix_polynomial_roots(monic(rng, 5, 3), np.zeros(12))  # 15 roots: direct
        assert count_fallbacks == [(31, 2, 2), (6, 3, 3)]

    def test_a_start_that_cannot_converge_falls_back(self, count_fallbacks):
        a = monic(np.random.default_rng(3), 30, 2)
        # every approximation on one point: the repulsion is infinite and the sweep breaks down
        z = matrix_polynomial_roots(a, np.full(58, 0.5 + 0.1j))
        assert len(count_fallbacks) == 1
        np.testing.assert_array_equal(np.sort_complex(z), np.sort_complex(companion_eigenvalues(a)))

    def test_double_root_is_left_to_lapack_or_found(self):
        # A(z) = diag(p(z), q(z)) with p and q sharing the root 0.5: a double root of det A makes
        # the iteration converge slowly; whichever path answers, both copies are there
        rng = np.random.default_rng(4)
        ring = lambda k: 0.9 * np.exp(1j * (np.arange(k) + rng.uniform(0, 1, k)) * 2 * np.pi / k)
        polys = [np.polynomial.polynomial.polyfromroots(np.concatenate([[0.5], ring(24)])).real for _ in range(2)]
        a = np.zeros((26, 2, 2))
        a[:, 0, 0], a[:, 1, 1] = polys
        start = companion_eigenvalues(a) * (1 + 1e-4)
        z = matrix_polynomial_roots(a, start[:-2])
        assert z.size == 50
        assert np.sum(np.abs(z - 0.5) < 1e-6) == 2
        assert matched_error(z, companion_eigenvalues(a)) < 1e-6

    @settings(max_examples=25, deadline=None)
    @given(seed=st.integers(0, 2**32 - 1), l=st.integers(1, 3), extra=st.integers(0, 12))
    def test_property_same_roots_as_lapack(self, seed, l, extra):
        rng = np.random.default_rng(seed)
        n = 50 // l + extra
        low = monic(rng, n - 1, l)
        high = np.concatenate([low[:-1] + 1e-2 * rng.standard_normal(low[:-1].shape), 0.3 * rng.standard_normal((1, l, l)), np.eye(l)[None]])
        z = matrix_polynomial_roots(high, companion_eigenvalues(low))
        assert matched_error(z, companion_eigenvalues(high)) < 1e-7

    def test_scaled_values_keep_the_null_vectors_and_do_not_overflow(self):
        a = monic(np.random.default_rng(7), 120, 3)
        z = np.array([0.3 + 0.4j, 0.99j, -1.5 + 2j, 1e4 + 1e4j])
        got = polyroots.scaled_values(a, z)
        for k, point in enumerate(z[:3]):
            want = sum(c * point**j for j, c in enumerate(a))
            if abs(point) > 1:
                want = want / point ** (len(a) - 1)
            np.testing.assert_allclose(got[k], want, rtol=1e-10, atol=1e-12 * np.abs(want).max())
        # |z|^120 = 1e530 would overflow; the scaled value tends to the leading coefficient I
        assert np.all(np.isfinite(got[3]))
        np.testing.assert_allclose(got[3], np.eye(3), atol=1e-3)

    @pytest.mark.parametrize(
        "coefficients, match",
        [
            (np.ones((3, 2, 3)), r"shape \(n \+ 1, l, l\)"),
            (np.ones((1, 2, 2)), r"n >= 1"),
            (np.ones((3, 2, 2)), "monic"),
        ],
    )
    def test_bad_coefficients(self, coefficients, match):
        with pytest.raises(ValueError, match=match):
            matrix_polynomial_roots(coefficients)
