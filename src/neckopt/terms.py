"""Polynomial term sets of LS-OPT's response surfaces, shared by the D-optimal design and the fits.

A term set is an integer exponent matrix ``E`` (p terms x n variables); term ``j`` at ``z`` is
``prod_i z_i ** E[j, i]``.  Term counts (docs/reference/lsopt-methods.md §1.6): linear ``n+1``; elliptic
(linear + pure squares) ``2n+1``; interaction (linear + cross terms) ``1+n+n(n-1)/2``;
quadratic ``(n+1)(n+2)/2``.
"""

from __future__ import annotations

import itertools

import numpy as np

TERM_SETS = ("linear", "elliptic", "interaction", "quadratic")


def exponents(kind: str, n: int) -> np.ndarray:
    if kind not in TERM_SETS:
        raise ValueError(f"unknown term set {kind!r}; choose from {TERM_SETS}")
    rows = [np.zeros(n, int)]
    eye = np.eye(n, dtype=int)
    rows += list(eye)
    if kind in ("elliptic", "quadratic"):
        rows += list(2 * eye)
    if kind in ("interaction", "quadratic"):
        rows += [eye[i] + eye[j] for i, j in itertools.combinations(range(n), 2)]
    return np.array(rows, dtype=int)


def n_terms(kind: str, n: int) -> int:
    return len(exponents(kind, n))


def term_labels(E: np.ndarray, names: list[str]) -> list[str]:
    out = []
    for row in E:
        parts = []
        for name, e in zip(names, row):
            if e == 1:
                parts.append(name)
            elif e > 1:
                parts.append(f"{name}^{e}")
        out.append("*".join(parts) if parts else "1")
    return out


def model_matrix(Z: np.ndarray, E: np.ndarray) -> np.ndarray:
    """Rows f(z)ᵀ for points ``Z`` (N x n)."""
    Z = np.atleast_2d(np.asarray(Z, float))
    return np.prod(Z[:, None, :] ** E[None, :, :], axis=2)


def model_gradient(z: np.ndarray, E: np.ndarray) -> np.ndarray:
    """d f(z) / dz as a (p x n) matrix at one point ``z``."""
    z = np.asarray(z, float)
    p, n = E.shape
    G = np.zeros((p, n))
    for k in range(n):
        ek = E[:, k]
        Ek = E.copy()
        Ek[:, k] = np.maximum(ek - 1, 0)
        G[:, k] = ek * np.prod(z[None, :] ** Ek, axis=1)
    return G
