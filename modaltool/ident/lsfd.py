"""Least-squares frequency-domain (LSFD) estimation of residues, residual terms and mode shapes.

With the poles known (from pLSCF), every FRF is linear in its unknowns, and the regressors
depend only on the poles and the frequency axis. So the whole FRF matrix is one real
least-squares problem with one right-hand side per FRF: the basis is factored once (QR) and
applied to all FRFs at once; there is no loop over FRFs.

Model, for an FRF of type ``k`` (0 receptance, 1 mobility, 2 accelerance) and ``s = j omega``::

    H_k(s) = s^k [ sum_r R_r / (s - lambda_r) + conj(R_r) / (s - conj(lambda_r))
                   + LR / s^2 + UR ]

``R_r`` are the receptance residues of :func:`modaltool.synth.frf_from_residues` (m/N/s). The
two residual terms are complex constants per FRF, in the receptance sense:

* lower residual ``LR / s^2`` (= ``-LR / omega^2``, an inverse mass, 1/kg): modes below the band.
  In accelerance it is the constant ``LR``; in mobility ``LR / s``.
* upper residual ``UR`` (a flexibility, m/N): modes above the band. In accelerance it is
  ``s^2 UR = -omega^2 UR``; in mobility ``s UR``.

Reference: W. Heylen, S. Lammens, P. Sas, *Modal Analysis Theory and Testing*, KU Leuven (1997),
ch. 3; B. Peeters et al., "The PolyMAX frequency-domain method", Shock and Vibration 11 (2004).
Conventions: ``docs/conventions.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..errors import DimensionError, IdentificationError
from ..frf import FRFSet, FRFType
from ..synth import frf_from_residues
from .quality import FitQuality, fit_quality

#: Relative size of a QR diagonal entry below which the basis is called rank deficient.
_RANK_TOL = 1e-10


@dataclass(frozen=True, eq=False)
class LSFDResult:
    """Residues, residual terms and synthesized FRFs of an LSFD fit.

    Attributes
    ----------
    frequency_hz : ndarray of float, shape (n_frequencies,)
        The lines of the fitted band, Hz.
    poles : ndarray of complex, shape (n_modes,)
        The poles used, rad/s (upper half plane).
    residues : ndarray of complex, shape (n_outputs, n_references, n_modes)
        Receptance residues ``R_r`` (m/N/s), whatever the FRF type fitted.
    lower_residuals, upper_residuals : ndarray of complex, shape (n_outputs, n_references), or None
        ``LR`` (1/kg) and ``UR`` (m/N) of the module docstring; ``None`` without residuals.
    synthesized : ndarray of complex, shape (n_outputs, n_references, n_frequencies)
        The fitted model over the band, in the units of ``frf_type``.
    quality : FitQuality
        Correlation and relative error of ``synthesized`` vs the measured FRFs, per FRF.
    frf_type : FRFType
    """

    frequency_hz: np.ndarray
    poles: np.ndarray
    residues: np.ndarray
    lower_residuals: np.ndarray | None
    upper_residuals: np.ndarray | None
    synthesized: np.ndarray
    quality: FitQuality
    frf_type: FRFType

    @property
    def fit_correlation(self) -> np.ndarray:
        """Per-FRF correlation, shape (n_outputs, n_references), 0..1."""
        return self.quality.correlation

    @classmethod
    def of_fit(cls, measured: FRFSet, poles: np.ndarray, residues: np.ndarray, lower_residuals: np.ndarray | None,
               upper_residuals: np.ndarray | None, synthesized: np.ndarray) -> "LSFDResult":
        """The result of a fit to ``measured`` (the band's lines), its quality computed against it."""
        return cls(
            frequency_hz=measured.frequency_hz,
            poles=poles,
            residues=residues,
            lower_residuals=lower_residuals,
            upper_residuals=upper_residuals,
            synthesized=synthesized,
            quality=fit_quality(measured.frf, synthesized),
            frf_type=measured.frf_type,
        )


def _check_poles(poles: np.ndarray) -> np.ndarray:
    p = np.asarray(poles, dtype=complex).reshape(-1)
    if p.size == 0:
        raise IdentificationError("LSFD needs at least one pole; none was given")
    if not np.all(np.isfinite(p)):
        raise IdentificationError(f"LSFD got non-finite poles: {p[~np.isfinite(p)].tolist()}")
    if np.any(p.imag <= 0):
        bad = p[p.imag <= 0]
        raise IdentificationError(f"LSFD needs poles in the upper half plane (imag > 0 rad/s), got {bad.tolist()}")
    return p


def basis(frequency_hz: np.ndarray, poles: np.ndarray, frf_type: FRFType, residuals: bool) -> np.ndarray:
    """The complex regressors of the LSFD model, one column per real unknown.

    Columns: for each mode ``Re R_r`` then ``Im R_r``; with residuals ``Re LR, Im LR, Re UR, Im UR``.

    Parameters
    ----------
    frequency_hz : ndarray of float, shape (n_frequencies,), Hz
    poles : ndarray of complex, shape (n_modes,), rad/s
    frf_type : FRFType
    residuals : bool

    Returns
    -------
    ndarray of complex, shape (n_frequencies, 2 n_modes [+ 4])
    """
    s = 2j * np.pi * np.asarray(frequency_hz, dtype=float)[:, None]
    k = frf_type.value
    if residuals and k < 2 and np.any(s == 0):
        raise DimensionError(
            f"the lower residual of a {frf_type.name.lower()} FRF is infinite at 0 Hz: start the band above 0 Hz"
        )
    power = s**k
    direct = 1.0 / (s - poles[None, :])
    mirror = 1.0 / (s - poles.conj()[None, :])
    cols = np.empty((s.shape[0], 2 * poles.size), dtype=complex)
    cols[:, 0::2] = (direct + mirror) * power
    cols[:, 1::2] = 1j * (direct - mirror) * power
    if not residuals:
        return cols
    low = np.ones_like(s) if k == 2 else 1.0 / s ** (2 - k)  # s^k / s^2, exact at 0 Hz for accelerance
    return np.hstack([cols, low, 1j * low, power, 1j * power])


def lsfd(frf: FRFSet, poles: np.ndarray, band_hz: tuple[float, float] | None = None, residuals: bool = True) -> LSFDResult:
    """Residues (and residual terms) of every FRF for given poles, by one shared least squares.

    Parameters
    ----------
    frf : FRFSet
        In any orientation; residues come back in the same ``(output, reference)`` layout.
    poles : ndarray of complex, shape (n_modes,)
        rad/s, upper half plane (``lambda = -zeta omega + j omega sqrt(1 - zeta^2)``).
    band_hz : (low, high), optional
        Lines used, Hz; all lines when omitted.
    residuals : bool
        Fit the lower and upper residual terms (module docstring).

    Returns
    -------
    LSFDResult

    Raises
    ------
    IdentificationError
        No, non-finite or lower-half-plane poles; duplicated poles or too few lines for the
        number of unknowns (rank-deficient basis).
    DimensionError
        A band with fewer than 2 lines, or a lower residual at 0 Hz for receptance/mobility.
    """
    p = _check_poles(poles)
    data = frf if band_hz is None else frf.band(*band_hz)
    f = data.frequency_hz
    b = basis(f, p, data.frf_type, residuals)
    n_unknowns = b.shape[1]
    if 2 * f.size < n_unknowns:
        raise IdentificationError(
            f"LSFD: {f.size} lines give {2 * f.size} real equations per FRF for {n_unknowns} unknowns "
            f"({p.size} modes{' + residuals' if residuals else ''}); widen the band"
        )
    a = np.vstack([b.real, b.imag])
    scale = np.linalg.norm(a, axis=0)
    scale[scale == 0] = 1.0
    q, r = scipy.linalg.qr(a / scale, mode="economic", check_finite=False)
    diag = np.abs(np.diag(r))
    if diag.min() < _RANK_TOL * diag.max():
        raise IdentificationError(
            f"LSFD basis is rank deficient (poles {np.round(p / (2 * np.pi), 3).tolist()} x 2 pi rad/s): "
            "two poles coincide or the band holds too few lines"
        )
    n_out, n_ref, n_f = data.frf.shape
    # Real GEMMs on the interleaved (re, im) float view of the complex data: no copies of the
    # FRFs, and half the work of complex products with a real factor.
    h = data.frf.reshape(n_out * n_ref, n_f).view(float)  # (n_frf, 2 n_f); FRFSet data is C-ordered
    q_interleaved = np.empty((2 * n_f, n_unknowns))
    q_interleaved[0::2], q_interleaved[1::2] = q[:n_f], q[n_f:]
    qty = (h @ q_interleaved).T  # Q^T [Re h; Im h]
    x = scipy.linalg.solve_triangular(r, qty, check_finite=False) / scale[:, None]  # (n_unknowns, n_frf)
    synthesized = (x.T @ np.ascontiguousarray(b.T).view(float)).view(complex).reshape(n_out, n_ref, n_f)
    m = p.size
    coef = x[0 : 2 * m : 2] + 1j * x[1 : 2 * m : 2]  # (n_modes, n_frf)
    residues = coef.T.reshape(n_out, n_ref, m)
    lower = upper = None
    if residuals:
        lower = (x[2 * m] + 1j * x[2 * m + 1]).reshape(n_out, n_ref)
        upper = (x[2 * m + 2] + 1j * x[2 * m + 3]).reshape(n_out, n_ref)
    return LSFDResult.of_fit(data, p, residues, lower, upper, synthesized)


def evaluate(
    frequency_hz: np.ndarray,
    poles: np.ndarray,
    residues: np.ndarray,
    lower_residuals: np.ndarray | None,
    upper_residuals: np.ndarray | None,
    frf_type: FRFType,
) -> np.ndarray:
    """The LSFD model of the module docstring at the given lines (residual terms optional).

    Parameters
    ----------
    frequency_hz : ndarray of float, shape (n_frequencies,), Hz
    poles : ndarray of complex, shape (n_modes,), rad/s
    residues : ndarray of complex, shape (n_outputs, n_references, n_modes), m/N/s
    lower_residuals, upper_residuals : ndarray of complex, shape (n_outputs, n_references), or None
        ``LR`` (1/kg) and ``UR`` (m/N).
    frf_type : FRFType

    Returns
    -------
    ndarray of complex, shape (n_outputs, n_references, n_frequencies), units of ``frf_type``
    """
    h = frf_from_residues(frequency_hz, poles, residues, frf_type)
    if lower_residuals is None and upper_residuals is None:
        return h
    b = basis(frequency_hz, np.asarray(poles, dtype=complex).reshape(-1), frf_type, residuals=True)[:, -4:]
    low = np.zeros(h.shape[:2], complex) if lower_residuals is None else np.asarray(lower_residuals, complex)
    up = np.zeros(h.shape[:2], complex) if upper_residuals is None else np.asarray(upper_residuals, complex)
    # basis columns: LR, j LR, UR, j UR with real coefficients; a complex coefficient on the first of each pair is the same.
    return h + low[..., None] * b[None, None, :, 0] + up[..., None] * b[None, None, :, 2]


@dataclass(frozen=True, eq=False)
class ModeShapes:
    """Mode shapes and participation factors split from polyreference residues.

    Attributes
    ----------
    shapes : ndarray of complex, shape (n_outputs, n_modes)
        Unit Euclidean norm, largest component real and positive (real when ``real_modes``).
    participation : ndarray of complex, shape (n_references, n_modes)
        ``L`` with ``R[o, j, r] ~ shapes[o, r] participation[j, r]`` (m/N/s).
    rank_one_fraction : ndarray of float, shape (n_modes,)
        ``sigma_1^2 / sum sigma_i^2`` of each mode's residue matrix: 1 when the residues are
        exactly one shape times one participation vector (always 1 for one reference).
    """

    shapes: np.ndarray
    participation: np.ndarray
    rank_one_fraction: np.ndarray


def _normalise(shapes: np.ndarray) -> np.ndarray:
    """Unit norm, largest component real positive (the :class:`~modaltool.modes.ModalModel` convention)."""
    norms = np.linalg.norm(shapes, axis=0)
    if np.any(norms == 0):
        raise IdentificationError(f"mode {int(np.argmax(norms == 0)) + 1} has a zero shape: no residue was fitted")
    out = shapes / norms
    big = out[np.argmax(np.abs(out), axis=0), np.arange(out.shape[1])]
    return out * (np.abs(big) / big)


def real_normal_shapes(shapes: np.ndarray) -> np.ndarray:
    """Real-normal-mode approximation: rotate each shape to maximise its real part, keep that.

    The angle ``theta = angle(sum psi^2) / 2`` maximises ``||Re(psi e^{-j theta})||``; the
    result is renormalised to unit norm with the largest component positive.

    Parameters
    ----------
    shapes : ndarray of complex, shape (n_dofs, n_modes)

    Returns
    -------
    ndarray of complex (zero imaginary part), shape (n_dofs, n_modes)
    """
    psi = np.asarray(shapes, dtype=complex)
    theta = 0.5 * np.angle(np.sum(psi * psi, axis=0))
    return _normalise((psi * np.exp(-1j * theta)).real.astype(complex))


def mode_shapes(residues: np.ndarray, real_modes: bool = False) -> ModeShapes:
    """Split residues ``R[o, j, r] = psi[o, r] L[j, r]`` into shapes and participation factors.

    The shape of mode ``r`` is the dominant left singular vector of the ``(n_outputs,
    n_references)`` residue matrix (least-squares rank-one fit over the references), the
    participation is what multiplies it.

    Parameters
    ----------
    residues : ndarray of complex, shape (n_outputs, n_references, n_modes)
    real_modes : bool
        Replace each shape by :func:`real_normal_shapes` and refit the participation to it.

    Returns
    -------
    ModeShapes
    """
    res = np.asarray(residues, dtype=complex)
    if res.ndim != 3:
        raise DimensionError(f"residues must be (n_outputs, n_references, n_modes), got shape {res.shape}")
    u, sv, vh = np.linalg.svd(np.moveaxis(res, 2, 0), full_matrices=False)  # batched over modes
    power = np.sum(sv**2, axis=1)
    if np.any(power == 0):
        raise IdentificationError(f"mode {int(np.argmax(power == 0)) + 1} has zero residues at every DOF")
    shapes = _normalise(u[:, :, 0].T)
    if real_modes:
        shapes = real_normal_shapes(shapes)
    # L = psi^H R for a unit-norm psi: the least-squares participation for that shape.
    participation = np.einsum("or,ojr->jr", shapes.conj(), res)
    return ModeShapes(shapes=shapes, participation=participation, rank_one_fraction=sv[:, 0] ** 2 / power)
