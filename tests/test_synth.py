"""Pole-residue synthesis against the direct 2-DOF-style modal sum."""

import numpy as np

from modaltool.modes import modal_from_poles, poles_from_modal
from modaltool.synth import add_noise, frf_from_residues, residues_from_real_modes


def test_pole_residue_equals_modal_sum():
    f = np.linspace(1, 3000, 500)
    fn, zeta = np.array([800.0, 2100.0]), np.array([0.02, 0.05])
    phi = np.array([[1.0, 0.5], [0.3, -1.2], [0.7, 0.2]])
    poles = poles_from_modal(fn, zeta)
    h = frf_from_residues(f, poles, residues_from_real_modes(phi, phi[:1], poles))
    w, wn = 2 * np.pi * f, 2 * np.pi * fn
    direct = sum(phi[:, None, r, None] * phi[None, :1, r, None] / (wn[r] ** 2 - w**2 + 2j * zeta[r] * wn[r] * w) for r in range(2))
    np.testing.assert_allclose(h, direct, rtol=1e-10)
    acc = frf_from_residues(f, poles, residues_from_real_modes(phi, phi[:1], poles), "accelerance")
    np.testing.assert_allclose(acc, -(w**2) * direct, rtol=1e-10)


def test_poles_round_trip():
    fn, zeta = modal_from_poles(poles_from_modal([1904.0, 2414.0], [0.0608, 0.0474]))
    np.testing.assert_allclose(fn, [1904.0, 2414.0])
    np.testing.assert_allclose(zeta, [0.0608, 0.0474])


def test_noise_level_is_relative():
    h = np.full((1, 1, 200000), 3.0 + 4.0j)
    noisy = add_noise(h, 0.02, np.random.default_rng(0))
    rel = np.abs(noisy - h) / np.abs(h)
    assert abs(np.sqrt(np.mean(rel**2)) - 0.02) < 2e-4
