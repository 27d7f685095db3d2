"""The identified modal model of one test condition: :class:`ModalModel`.

Pole convention: ``lambda_r = -zeta_r omega_r + 1j omega_r sqrt(1 - zeta_r^2)`` with ``omega_r``
the undamped natural frequency in rad/s; ``natural_frequencies_hz = omega_r / 2 pi``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .errors import DimensionError
from .frf import DOF, Condition, FRFType


def poles_from_modal(natural_frequencies_hz: np.ndarray, damping_ratios: np.ndarray) -> np.ndarray:
    """Complex poles (rad/s, upper half plane) from natural frequencies (Hz) and damping ratios."""
    omega = 2 * np.pi * np.asarray(natural_frequencies_hz, dtype=float)
    zeta = np.asarray(damping_ratios, dtype=float)
    return -zeta * omega + 1j * omega * np.sqrt(np.clip(1 - zeta**2, 0, None))


def modal_from_poles(poles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequencies (Hz) and damping ratios of complex poles in rad/s."""
    poles = np.asarray(poles, dtype=complex)
    omega = np.abs(poles)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(omega > 0, -poles.real / omega, 0.0)
    return omega / (2 * np.pi), zeta


def _complex_to_json(a: np.ndarray | None) -> Any:
    if a is None:
        return None
    a = np.asarray(a)
    return {"shape": list(a.shape), "re": a.real.ravel().tolist(), "im": a.imag.ravel().tolist()}


def _complex_from_json(d: Any) -> np.ndarray | None:
    if d is None:
        return None
    return (np.asarray(d["re"], float) + 1j * np.asarray(d["im"], float)).reshape(d["shape"])


@dataclass(frozen=True, eq=False)
class ModalModel:
    """Modes of one condition as identified from FRFs.

    Attributes
    ----------
    natural_frequencies_hz : ndarray of float, shape (n_modes,)
        Undamped natural frequencies |lambda| / 2 pi, Hz, ascending.
    damping_ratios : ndarray of float, shape (n_modes,)
        Viscous damping ratios (0.0608 = 6.08 %).
    mode_shapes : ndarray of complex, shape (n_dofs, n_modes)
        Complex shapes at ``dofs``, each scaled to unit Euclidean norm with its largest
        component real and positive.
    dofs : tuple of DOF, length n_dofs
        Where the shapes are known (the impact points in a roving-hammer test).
    reference_dofs : tuple of DOF
        The fixed DOFs (polyreference dimension) used in the fit.
    participation_factors : ndarray of complex, shape (n_references, n_modes), optional
    residues : ndarray of complex, shape (n_dofs, n_references, n_modes), optional
        Modal constants of ``H = sum_r R_r/(j w - lambda_r) + conj(R_r)/(j w - conj(lambda_r))``
        in the receptance sense of the fitted ``frf_type`` (see ``ident.lsfd``).
    lower_residuals, upper_residuals : ndarray of complex, shape (n_dofs, n_references), optional
    mpc, mpd_deg : ndarray of float, shape (n_modes,), optional
        Modal phase collinearity (0..1) and mean phase deviation (degrees).
    fit_correlation : ndarray of float, shape (n_dofs, n_references), optional
        Correlation (0..1) of synthesized vs measured FRF per line.
    condition : Condition
    frf_type : FRFType
    """

    natural_frequencies_hz: np.ndarray
    damping_ratios: np.ndarray
    mode_shapes: np.ndarray
    dofs: tuple[DOF, ...]
    reference_dofs: tuple[DOF, ...] = ()
    participation_factors: np.ndarray | None = None
    residues: np.ndarray | None = None
    lower_residuals: np.ndarray | None = None
    upper_residuals: np.ndarray | None = None
    mpc: np.ndarray | None = None
    mpd_deg: np.ndarray | None = None
    fit_correlation: np.ndarray | None = None
    condition: Condition = field(default_factory=Condition)
    frf_type: FRFType = FRFType.ACCELERANCE
    metadata: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        f = np.array(self.natural_frequencies_hz, dtype=float).reshape(-1)
        z = np.array(self.damping_ratios, dtype=float).reshape(-1)
        shapes = np.array(self.mode_shapes, dtype=complex)
        if shapes.ndim == 1:
            shapes = shapes[:, None]
        if z.shape != f.shape or shapes.ndim != 2 or shapes.shape[1] != f.size:
            raise DimensionError(
                f"modal model: {f.size} frequencies, {z.size} damping ratios and mode shapes {shapes.shape} "
                "must agree (mode_shapes is (n_dofs, n_modes))"
            )
        dofs = tuple(d if isinstance(d, DOF) else DOF.parse(d) if isinstance(d, str) else DOF(*d) for d in self.dofs)
        if len(dofs) != shapes.shape[0]:
            raise DimensionError(f"modal model: {len(dofs)} DOFs for mode shapes with {shapes.shape[0]} rows")
        refs = tuple(d if isinstance(d, DOF) else DOF.parse(d) if isinstance(d, str) else DOF(*d) for d in self.reference_dofs)
        for name, arr in (("natural frequencies", f), ("damping ratios", z), ("mode shapes", shapes)):
            if not np.all(np.isfinite(arr)):
                raise DimensionError(f"modal model: {name} contain NaN or inf")
        object.__setattr__(self, "natural_frequencies_hz", f)
        object.__setattr__(self, "damping_ratios", z)
        object.__setattr__(self, "mode_shapes", shapes)
        object.__setattr__(self, "dofs", dofs)
        object.__setattr__(self, "reference_dofs", refs)
        object.__setattr__(self, "frf_type", FRFType.parse(self.frf_type))

    @property
    def n_modes(self) -> int:
        return self.natural_frequencies_hz.size

    @property
    def poles(self) -> np.ndarray:
        """Complex poles, rad/s, shape (n_modes,)."""
        return poles_from_modal(self.natural_frequencies_hz, self.damping_ratios)

    def table(self) -> list[dict]:
        """One JSON-ready row per mode (``frequency_hz``, ``damping_ratio``, ``mpc``, ...)."""
        rows = []
        for r in range(self.n_modes):
            row = {
                "mode": r + 1,
                "frequency_hz": float(self.natural_frequencies_hz[r]),
                "damping_ratio": float(self.damping_ratios[r]),
            }
            if self.mpc is not None:
                row["mpc"] = float(self.mpc[r])
            if self.mpd_deg is not None:
                row["mpd_deg"] = float(self.mpd_deg[r])
            rows.append(row)
        return rows

    def select_modes(self, index: "list[int] | np.ndarray") -> "ModalModel":
        """A model with only the modes at ``index`` (per-mode arrays sliced, the rest kept)."""
        idx = np.asarray(index, dtype=int)

        def pick(a: np.ndarray | None, axis: int) -> np.ndarray | None:
            return None if a is None else np.take(a, idx, axis=axis)

        return replace(
            self,
            natural_frequencies_hz=self.natural_frequencies_hz[idx],
            damping_ratios=self.damping_ratios[idx],
            mode_shapes=self.mode_shapes[:, idx],
            participation_factors=pick(self.participation_factors, 1),
            residues=pick(self.residues, 2),
            mpc=pick(self.mpc, 0),
            mpd_deg=pick(self.mpd_deg, 0),
            metadata=dict(self.metadata),
        )

    def to_dict(self) -> dict:
        """Lossless JSON-ready form (complex arrays as ``{shape, re, im}``)."""

        def real(a: np.ndarray | None) -> Any:
            return None if a is None else np.asarray(a, float).tolist()

        return {
            "natural_frequencies_hz": self.natural_frequencies_hz.tolist(),
            "damping_ratios": self.damping_ratios.tolist(),
            "mode_shapes": _complex_to_json(self.mode_shapes),
            "dofs": [str(d) for d in self.dofs],
            "reference_dofs": [str(d) for d in self.reference_dofs],
            "participation_factors": _complex_to_json(self.participation_factors),
            "residues": _complex_to_json(self.residues),
            "lower_residuals": _complex_to_json(self.lower_residuals),
            "upper_residuals": _complex_to_json(self.upper_residuals),
            "mpc": real(self.mpc),
            "mpd_deg": real(self.mpd_deg),
            "fit_correlation": real(self.fit_correlation),
            "pressure_pa": self.condition.pressure_pa,
            "label": self.condition.label,
            "frf_type": self.frf_type.name.lower(),
            "metadata": self.metadata,
        }

    @classmethod
    def from_dict(cls, d: dict) -> "ModalModel":
        """Inverse of :meth:`to_dict`."""

        def real(a: Any) -> np.ndarray | None:
            return None if a is None else np.asarray(a, float)

        return cls(
            natural_frequencies_hz=np.asarray(d["natural_frequencies_hz"], float),
            damping_ratios=np.asarray(d["damping_ratios"], float),
            mode_shapes=_complex_from_json(d["mode_shapes"]),
            dofs=tuple(DOF.parse(s) for s in d["dofs"]),
            reference_dofs=tuple(DOF.parse(s) for s in d.get("reference_dofs", [])),
            participation_factors=_complex_from_json(d.get("participation_factors")),
            residues=_complex_from_json(d.get("residues")),
            lower_residuals=_complex_from_json(d.get("lower_residuals")),
            upper_residuals=_complex_from_json(d.get("upper_residuals")),
            mpc=real(d.get("mpc")),
            mpd_deg=real(d.get("mpd_deg")),
            fit_correlation=real(d.get("fit_correlation")),
            condition=Condition(d.get("pressure_pa"), d.get("label", "")),
            frf_type=FRFType.parse(d.get("frf_type", "accelerance")),
            metadata=dict(d.get("metadata", {})),
        )
