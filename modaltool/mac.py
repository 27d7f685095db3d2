"""Modal Assurance Criterion and its relatives: MAC, AutoMAC, modal scale factor, COMAC.

Reference: R. J. Allemang, "The modal assurance criterion - twenty years of use and abuse",
Sound and Vibration 37 (2003) 14-23.

Shapes are columns: ``(n_dofs, n_modes)``, complex or real, on the same DOFs in the same order.
"""

from __future__ import annotations

import numpy as np

from .errors import DimensionError


def _columns(shapes: np.ndarray, name: str) -> np.ndarray:
    a = np.asarray(shapes)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2:
        raise DimensionError(f"{name} must be (n_dofs, n_modes), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise DimensionError(f"{name} contain NaN or inf")
    return a.astype(complex)


def _pair(a: np.ndarray, b: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    a = _columns(a, "shapes a")
    b = a if b is None else _columns(b, "shapes b")
    if a.shape[0] != b.shape[0]:
        raise DimensionError(f"shapes a have {a.shape[0]} DOFs but shapes b have {b.shape[0]}")
    return a, b


def mac(a: np.ndarray, b: np.ndarray | None = None) -> np.ndarray:
    """MAC between every column of ``a`` and every column of ``b`` (AutoMAC when ``b`` is None).

    ``MAC_ij = |a_i^H b_j|^2 / ((a_i^H a_i)(b_j^H b_j))``: 1 for collinear shapes (whatever
    complex scale), 0 for orthogonal ones. A zero shape gives a DimensionError rather than NaN.

    Parameters
    ----------
    a : ndarray, shape (n_dofs, n_a)
    b : ndarray, shape (n_dofs, n_b), optional

    Returns
    -------
    ndarray of float, shape (n_a, n_b), values in [0, 1]
    """
    a, b = _pair(a, b)
    na = np.einsum("ij,ij->j", a.conj(), a).real
    nb = np.einsum("ij,ij->j", b.conj(), b).real
    if np.any(na == 0) or np.any(nb == 0):
        raise DimensionError("MAC of a zero shape is undefined")
    cross = np.abs(a.conj().T @ b) ** 2
    return np.clip(cross / np.outer(na, nb), 0.0, 1.0)


def modal_scale_factor(a: np.ndarray, b: np.ndarray | None = None) -> np.ndarray:
    """Modal scale factor ``MSF_ij`` such that ``a_i ~ MSF_ij b_j`` in the least-squares sense.

    Returns
    -------
    ndarray of complex, shape (n_a, n_b)
    """
    a, b = _pair(a, b)
    nb = np.einsum("ij,ij->j", b.conj(), b).real
    if np.any(nb == 0):
        raise DimensionError("modal scale factor against a zero shape is undefined")
    return (b.conj().T @ a).T / nb[None, :]


def comac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Coordinate MAC of paired shapes (column i of ``a`` pairs with column i of ``b``).

    Low COMAC flags the DOFs where two sets of shapes disagree.

    Returns
    -------
    ndarray of float, shape (n_dofs,), values in [0, 1]
    """
    a, b = _pair(a, b)
    if a.shape[1] != b.shape[1]:
        raise DimensionError(f"COMAC needs paired shapes: {a.shape[1]} vs {b.shape[1]} modes")
    num = np.abs(np.sum(a * b.conj(), axis=1)) ** 2
    den = np.sum(np.abs(a) ** 2, axis=1) * np.sum(np.abs(b) ** 2, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(den > 0, num / den, 0.0)
    return np.clip(out, 0.0, 1.0)
