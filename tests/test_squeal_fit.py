"""Fitting k1, k2, c1, c2 of the squeal model to a measured pair."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from modaltool.errors import ParameterError
from modaltool.squeal.cea import critical_friction, eigenvalues, modes, undamped_natural_frequencies_hz
from modaltool.squeal.fit import exact_solutions, fit_to_pair
from modaltool.squeal.model import TEOH2013

MEASURED = (1904.0, 0.0608, 2414.0, 0.0474)


@pytest.fixture(scope="module")
def fit():
    return fit_to_pair(*MEASURED, TEOH2013)


def model_pair(params):
    m = modes(params, 0.0)
    return m.natural_frequency_hz, m.damping_ratio


class TestMeasuredPair:
    def test_reproduced_to_001_percent(self, fit):
        assert fit.exact and not fit.warnings
        f, z = model_pair(fit.params)
        assert np.allclose(f, [1904.0, 2414.0], rtol=1e-4)
        assert np.allclose(z, [0.0608, 0.0474], rtol=1e-4)
        # The cubic gives the roots to round-off, far below the 0.01 % acceptance bar.
        assert fit.solution.residual < 1e-10

    def test_other_parameters_from_base(self, fit):
        for name in ("m", "k3", "k4", "theta1_deg", "theta2_deg", "normal_load", "belt_speed"):
            assert getattr(fit.params, name) == getattr(TEOH2013, name)

    def test_every_valid_solution_reported(self, fit):
        valid = fit.valid_solutions
        assert len(valid) == 2
        for s in valid:
            f, z = model_pair(s.params)
            assert np.allclose(f, [1904.0, 2414.0], rtol=1e-10) and np.allclose(z, [0.0608, 0.0474], rtol=1e-10)
            assert min(s.values.values()) > 0
        # The two are the x/y mirror images of each other: c1 and c2 swap.
        a, b = valid
        assert a.values["c1"] == pytest.approx(b.values["c2"], rel=1e-9)
        assert {a.lower_mode_axis, b.lower_mode_axis} == {"x", "y"}

    def test_kept_solution_and_reason(self, fit):
        # The base (paper Table 2) has its lower mode along y; the kept fit keeps that assignment.
        assert fit.solution.lower_mode_axis == "y"
        assert "lower mode is along y as in the base model" in fit.reason
        assert fit.params.k1 == pytest.approx(154.2567e6, rel=1e-6)
        assert fit.params.k2 == pytest.approx(180.6281e6, rel=1e-6)
        assert fit.params.c1 == pytest.approx(5211.38, rel=1e-6)
        assert fit.params.c2 == pytest.approx(7226.85, rel=1e-6)

    def test_beats_paper_fit(self, fit):
        # Paper Table 2 left 9.5 % and 5.4 % frequency errors (this model: 9.7 %, 5.6 %).
        paper = np.abs(undamped_natural_frequencies_hz(TEOH2013) / [1904.0, 2414.0] - 1)
        assert paper.round(3).tolist() == [0.097, 0.056]
        assert max(abs(e) for e in fit.solution.frequency_error) < 1e-10

    def test_fitted_model_critical_friction(self, fit):
        cf = critical_friction(fit.params)
        # Stiffer, more damped model: it squeals later than the paper's (0.4314) and higher.
        assert cf.mu_c == pytest.approx(0.4846, abs=1e-4)
        assert cf.frequency_hz == pytest.approx(2175.5, abs=0.1)
        assert 1904.0 < cf.frequency_hz < 2414.0

    def test_all_exact_solutions_share_the_root_locus(self, fit):
        # Friction only changes k12 k21 in the characteristic polynomial, independent of the fit.
        a, b = (s.params for s in fit.valid_solutions)
        mu = np.linspace(0.0, 1.0, 21)
        assert np.allclose(np.sort_complex(eigenvalues(a, mu)), np.sort_complex(eigenvalues(b, mu)), rtol=1e-9)
        assert critical_friction(a).mu_c == pytest.approx(critical_friction(b).mu_c, rel=1e-9)
        # ... but not the mode shapes: the x/y roles are swapped.
        assert a.k1 != pytest.approx(b.k1, rel=1e-3)

    def test_order_of_pair_does_not_matter(self, fit):
        swapped = fit_to_pair(2414.0, 0.0474, 1904.0, 0.0608, TEOH2013)
        assert swapped.params == fit.params

    def test_exact_solutions_recover_known_parameters(self):
        # Round trip: poles of a known model -> the cubic finds that model among its solutions.
        truth = TEOH2013.with_values(k1=80e6, k2=30e6, c1=900.0, c2=2500.0)
        f, z = model_pair(truth)
        found = exact_solutions(f, z, truth)
        errors = [max(abs(s[k] / getattr(truth, k) - 1) for k in ("k1", "k2", "c1", "c2")) for s in found]
        assert min(errors) < 1e-9


class TestNoExactSolution:
    def test_below_contact_frequencies(self):
        # 500/800 Hz is below what k3, k4 alone give (1622/2202 Hz with k1 = k2 = 1 N/m).
        assert undamped_natural_frequencies_hz(TEOH2013.with_values(k1=1.0, k2=1.0))[0] > 1600
        r = fit_to_pair(500.0, 0.0608, 800.0, 0.0474, TEOH2013)
        assert not r.exact
        assert r.warnings and "no exact solution with positive k1, k2, c1, c2" in r.warnings[0]
        assert r.reason.startswith("least-squares best")
        assert len(r.solutions) == 1 and r.solution.physical
        # The best compromise drives the drum stiffness to its lower bound.
        assert r.params.k1 < 10.0 and r.params.k2 < 10.0
        assert r.solution.residual > 1.0

    def test_least_squares_improves_on_base(self):
        r = fit_to_pair(2000.0, 0.06, 2001.0, 0.06, TEOH2013)
        assert not r.exact
        # Least squares minimises the sum of squared relative errors: lower than at its start (the base).
        f, z = model_pair(TEOH2013)
        base_cost = np.sum((f / [2000.0, 2001.0] - 1) ** 2) + np.sum((z / 0.06 - 1) ** 2)
        cost = np.sum(np.square(r.solution.frequency_error)) + np.sum(np.square(r.solution.damping_error))
        assert cost < 0.2 * base_cost
        # The coupling k12s splits the modes: no positive k1, k2 brings them within 1 Hz.
        assert r.solution.frequency_error[1] - r.solution.frequency_error[0] > 0.1


class TestErrors:
    @pytest.mark.parametrize("pair", [(0.0, 0.05, 2414.0, 0.05), (1904.0, 0.05, np.nan, 0.05)])
    def test_bad_frequency(self, pair):
        with pytest.raises(ParameterError, match="pair frequencies .* must be finite and > 0"):
            fit_to_pair(*pair, TEOH2013)

    @pytest.mark.parametrize("zeta", [0.0, 6.08, -0.01])
    def test_bad_damping(self, zeta):
        with pytest.raises(ParameterError, match=r"damping ratios .* must lie in \(0, 1\)"):
            fit_to_pair(1904.0, zeta, 2414.0, 0.0474, TEOH2013)


@settings(max_examples=30, deadline=None)
@given(k1=st.floats(10e6, 500e6), k2=st.floats(10e6, 500e6), c1=st.floats(100.0, 20000.0), c2=st.floats(100.0, 20000.0))
def test_fit_recovers_any_model(k1, k2, c1, c2):
    """Round trip: the modes of a known model -> the fit is exact and lists that model."""
    truth = TEOH2013.with_values(k1=k1, k2=k2, c1=c1, c2=c2)
    m = modes(truth, 0.0)
    # Overdamped or nearly coincident modes are not a measured pair; the strategy rarely draws them.
    assume(np.all(m.damping_ratio < 0.9) and np.all(m.frequency_hz > 0))
    fit = fit_to_pair(m.natural_frequency_hz[0], m.damping_ratio[0], m.natural_frequency_hz[1], m.damping_ratio[1], truth)
    assert fit.exact
    closest = min(max(abs(s.values[k] / getattr(truth, k) - 1) for k in ("k1", "k2", "c1", "c2")) for s in fit.valid_solutions)
    assert closest < 1e-6
    # The truth is its own base, so the kept solution is the truth itself.
    assert fit.solution.distance_to_base < 1e-6
