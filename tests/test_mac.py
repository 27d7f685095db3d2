"""MAC family: analytic properties."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from modaltool.errors import DimensionError
from modaltool.mac import comac, mac, modal_scale_factor

shapes = arrays(np.float64, (8, 3), elements=st.floats(-1, 1)).filter(lambda a: np.all(np.linalg.norm(a, axis=0) > 1e-3))


class TestMAC:
    @settings(max_examples=50)
    @given(shapes)
    def test_diagonal_symmetric_bounded(self, a):
        m = mac(a)
        np.testing.assert_allclose(np.diag(m), 1.0, rtol=1e-12)
        np.testing.assert_allclose(m, m.T, atol=1e-12)
        assert np.all((m >= 0) & (m <= 1))

    @settings(max_examples=50)
    @given(shapes, st.complex_numbers(min_magnitude=1e-3, max_magnitude=1e3))
    def test_complex_scaling_invariant(self, a, s):
        np.testing.assert_allclose(mac(a * s, a), mac(a), atol=1e-9)

    def test_orthogonal(self):
        q, _ = np.linalg.qr(np.random.default_rng(1).normal(size=(10, 4)))
        np.testing.assert_allclose(mac(q), np.eye(4), atol=1e-12)

    def test_zero_shape_refused(self):
        with pytest.raises(DimensionError, match="zero shape"):
            mac(np.zeros((4, 1)), np.ones((4, 1)))

    def test_dof_mismatch(self):
        with pytest.raises(DimensionError, match="4 DOFs but shapes b have 5"):
            mac(np.ones((4, 1)), np.ones((5, 1)))


def test_modal_scale_factor_recovers_scale():
    a = np.random.default_rng(2).normal(size=(6, 2))
    msf = modal_scale_factor((2 - 3j) * a, a)
    np.testing.assert_allclose(np.diag(msf), 2 - 3j)


def test_comac_identical_is_one_and_flags_bad_dof():
    a = np.random.default_rng(3).normal(size=(6, 3))
    np.testing.assert_allclose(comac(a, a), 1.0)
    b = a.copy()
    b[2] = [1.0, -5.0, 2.0]
    c = comac(a, b)
    assert np.argmin(c) == 2 and c[2] < 0.9
