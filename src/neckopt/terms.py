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
    """Rows f(z)ᵀ for points ``Z`` (N x n).  Linear terms are ``[1, z_1 … z_n]`` as they stand:
    the same numbers as the products (``1 · z`` is ``z``), without a power and a product per
    term (the metamodel search asks for one row some 20 000 times an iteration)."""
    Z = np.atleast_2d(np.asarray(Z, float))
    if _is_linear(E):
        return np.hstack([np.ones((len(Z), 1)), Z])
    return np.prod(Z[:, None, :] ** E[None, :, :], axis=2)


def _is_linear(E: np.ndarray) -> bool:
    key = (E.shape, E.dtype.str, E.tobytes())
    if key not in _LINEAR:
        n = E.shape[1]
        _LINEAR[key] = E.shape == (n + 1, n) and np.array_equal(E, exponents("linear", n))
    return _LINEAR[key]


_LINEAR: dict = {}


def model_gradient(z: np.ndarray, E: np.ndarray) -> np.ndarray:
    """d f(z) / dz as a (p x n) matrix at one point ``z``: column ``k`` is ``E[:, k]`` times the
    terms with variable ``k``'s exponent lowered by one (all ``n`` columns in one array; C order,
    as the products with it are summed in an order that depends on the layout)."""
    z = np.asarray(z, float)
    return np.ascontiguousarray((E.T * np.prod(z ** _lowered_exponents(E), axis=2)).T)


def _lowered_exponents(E: np.ndarray) -> np.ndarray:
    """(n x p x n): slice ``k`` is ``E`` with column ``k`` lowered by one (not below 0)."""
    key = (E.shape, E.dtype.str, E.tobytes())
    if key not in _LOWERED:
        n = E.shape[1]
        low = np.repeat(E[None, :, :], n, axis=0)
        for k in range(n):
            low[k, :, k] = np.maximum(E[:, k] - 1, 0)
        _LOWERED[key] = low
    return _LOWERED[key]


_LOWERED: dict = {}  # a study's few term sets
