"""The surface seam: :class:`Surface` (scikit-learn's fit/predict shape, plus the gradient and
leave-one-out residuals the SRSM loop and the report use), the registry :data:`SURFACES`, and
:func:`fit_surfaces`, which fits one surface per scalar response and one per history.

A surface is fitted in the region's normalised coordinates; ``Y`` is one output (N,) or many
(N x m, the samples of a history).  After ``fit`` it has ``region``, ``diagnostics``
(:class:`FitDiagnostics`) and ``loo_residuals`` (leave-one-out residuals, NaN where the method
has none).  To add one: subclass :class:`Surface`, register it, test it with
``tests/test_plugins.py``'s conformance checks.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..registry import Registry


@dataclass
class FitDiagnostics:
    n_points: int
    n_terms: int
    r2: np.ndarray
    r2_adj: np.ndarray
    rmse: np.ndarray  # sqrt(SSE / N)
    sigma: np.ndarray  # sqrt(SSE / (N - p)), the residual standard error
    press: np.ndarray
    press_rmse: np.ndarray  # sqrt(PRESS / N)
    r2_pred: np.ndarray  # 1 - PRESS / SST


def diagnostics(Y, fitted, loo_residuals, n_params=np.nan) -> FitDiagnostics:
    """R², RMSE and PRESS-style errors (from leave-one-out residuals), per output."""
    Y = np.asarray(Y, float)
    Y = Y[:, None] if Y.ndim == 1 else Y
    fitted = np.asarray(fitted, float).reshape(Y.shape)
    loo = np.asarray(loo_residuals, float).reshape(Y.shape)
    N = len(Y)
    sse = np.sum((Y - fitted) ** 2, axis=0)
    sst = np.sum((Y - Y.mean(axis=0)) ** 2, axis=0)
    press = np.sum(loo**2, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        r2 = np.where(sst > 0, 1 - sse / sst, 1.0)
        r2_pred = np.where(sst > 0, 1 - press / sst, np.nan)
    nan = np.full_like(r2, np.nan)
    return FitDiagnostics(N, n_params, r2, nan, np.sqrt(sse / N), nan, press, np.sqrt(press / N), r2_pred)


class Surface(ABC):
    """A response surface: ``fit(X, Y, region)`` / ``predict(X)`` / ``gradient(x)``.  Its options
    (if any) are a block of the study's ``strategy`` named by ``options_key`` (``kriging:
    {kernel: matern52}``), passed to the constructor as keyword arguments."""

    #: the polynomial term set the designs for this surface are made for (docs/reference/lsopt-methods.md §1.6)
    design_terms: str = "linear"
    Options = None  # its block in the study's strategy, if any (a registry.Options model)
    options_key: str | None = None

    def __init__(self, seed: int = 0):
        self.seed = seed

    @classmethod
    def min_points(cls, n: int) -> int:
        """The fewest points that determine the surface in ``n`` variables."""
        return n + 2

    @abstractmethod
    def fit(self, X, Y, region) -> "Surface":
        """Fit to points ``X`` (N x n, physical units) and outputs ``Y`` ((N,) or (N x m)) in
        ``region``; raise ``ValueError`` when the points cannot determine the surface."""

    @abstractmethod
    def predict(self, X):
        """(M,) or (M x m) at points ``X`` (M x n); one point (n,) gives a scalar or (m,)."""

    @abstractmethod
    def gradient(self, x):
        """d prediction / dx in physical units at one point: (n,) or (m x n)."""


#: ``strategy.surface`` -> the Surface class
SURFACES = Registry(
    "surface",
    {
        "linear": "neckopt.surrogate.polynomial:LinearSurface",
        "elliptic": "neckopt.surrogate.polynomial:EllipticSurface",
        "interaction": "neckopt.surrogate.polynomial:InteractionSurface",
        "quadratic": "neckopt.surrogate.polynomial:QuadraticSurface",
        "kriging": "neckopt.surrogate.kriging:KrigingSurface",
        "rbf": "neckopt.surrogate.rbf:RBFSurface",
        "neural": "neckopt.surrogate.neural:NeuralSurface",
    },
)


def one_blas_thread():
    """A context in which BLAS and LAPACK run on one thread.  Surfaces work on matrices of a few
    hundred rows, where OpenBLAS's threads cost more than they share: on a 2-core machine a
    Kriging fit of 60 points took 2.5 s with them and 0.16 s without (benchmarks/surrogate_fit_time.py)."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(1, user_api="blas")


def make_surface(kind: str, seed: int = 0, options=None) -> Surface:
    """A new, unfitted surface of a registered ``kind``; ``options``: its options block (default:
    its defaults)."""
    cls = SURFACES.get(kind)
    return cls(seed=seed, **dict(options)) if options is not None and cls.Options is not None else cls(seed=seed)


def surface_options(strategy):
    """The options block of the strategy's surface (``strategy.kriging``), or ``None``."""
    key = SURFACES.get(strategy.surface).options_key
    return getattr(strategy, key, None) if key else None


def design_terms(kind: str) -> str:
    """The polynomial term set designs are made for, for surfaces of ``kind``."""
    return SURFACES.get(kind).design_terms


def min_points(kind: str, n: int) -> int:
    return SURFACES.get(kind).min_points(n)


class Surfaces(NamedTuple):
    """The surfaces of one fit by output name, in the order :func:`fit_surfaces` takes the data."""

    scalars: dict
    curves: dict


def fit_surfaces(kind: str, X, scalars: dict, curves: dict, region, seed: int = 0, options=None) -> Surfaces:
    """:class:`Surfaces`: one surface of ``kind`` (with its ``options``) per scalar output
    ``scalars[name]`` (N,) and per history ``curves[name]`` (N x samples) at the points ``X``;
    ``ValueError`` when there are too few points or they do not determine a surface."""
    X = np.atleast_2d(np.asarray(X, float))
    need = min_points(kind, X.shape[1])
    if len(X) < need:
        raise ValueError(f"{len(X)} successful runs are too few for a {kind} surface")
    with one_blas_thread():
        fitted_scalars = {
            n: make_surface(kind, seed, options).fit(X, np.asarray(y, float), region) for n, y in scalars.items()
        }
        fitted_curves = {
            n: make_surface(kind, seed, options).fit(X, np.asarray(Y, float), region) for n, Y in curves.items()
        }
    return Surfaces(fitted_scalars, fitted_curves)
