"""Feed-forward neural-network ensembles (scikit-learn MLPRegressor), as LS-OPT's FFNN
ensembles: several networks from different seeded starts, averaged; normalised inputs and
standardised outputs; histories through a reduced basis.  Leave-one-out residuals come from
explicit refits (no closed form exists): N more ensemble fits, so only with ``loo=True``
(otherwise the PRESS diagnostics are NaN)."""
from __future__ import annotations

import numpy as np

from ._common import ReducedBasis, diagnostics


class NeuralSurface:
    def __init__(self, seed=0, members: int = 5, hidden=None, energy: float = 0.9999, loo: bool = False):
        self.seed, self.members, self.hidden, self.energy, self.loo = seed, members, hidden, energy, loo

    def _fit_ensemble(self, Z, T):
        from sklearn.neural_network import MLPRegressor
        hidden = self.hidden or (max(4, 2 * Z.shape[1]),)
        mu, sd = T.mean(axis=0), T.std(axis=0)
        sd = np.where(sd > 0, sd, 1.0)
        nets = []
        for k in range(self.members):
            net = MLPRegressor(hidden_layer_sizes=hidden, activation="tanh", solver="lbfgs", alpha=1e-4,
                               max_iter=2000, random_state=self.seed * 1000 + k, tol=1e-8)
            target = (T - mu) / sd
            nets.append(net.fit(Z, target[:, 0] if target.shape[1] == 1 else target))
        return nets, mu, sd

    @staticmethod
    def _predict_ensemble(ens, Z):
        nets, mu, sd = ens
        out = np.mean([np.asarray(n.predict(Z)).reshape(len(Z), -1) for n in nets], axis=0)
        return out * sd + mu

    def fit(self, X, Y, region):
        import warnings

        from sklearn.exceptions import ConvergenceWarning
        X = np.atleast_2d(np.asarray(X, float))
        Y = np.asarray(Y, float)
        self._single = Y.ndim == 1
        self.region = region
        Z = region.to_unit(X)
        self.basis = None if self._single else ReducedBasis(Y, self.energy)
        T = Y[:, None] if self._single else self.basis.scores
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            self.ensemble = self._fit_ensemble(Z, T)
            fitted = self._predict_ensemble(self.ensemble, Z)
            loo = np.full_like(T, np.nan)
            if self.loo:
                for i in range(len(Z)):
                    m = np.arange(len(Z)) != i
                    ens = self._fit_ensemble(Z[m], T[m])
                    loo[i] = T[i] - self._predict_ensemble(ens, Z[i:i + 1])[0]
        if self._single:
            self.loo_residuals = loo[:, 0]
            self.diagnostics = diagnostics(Y, fitted[:, 0], self.loo_residuals)
        else:
            self.loo_residuals = loo @ self.basis.components
            self.diagnostics = diagnostics(Y, self.basis.expand(fitted), self.loo_residuals)
        return self

    def predict(self, X):
        X = np.asarray(X, float)
        one = X.ndim == 1
        T = self._predict_ensemble(self.ensemble, self.region.to_unit(np.atleast_2d(X)))
        out = T[:, 0] if self._single else self.basis.expand(T)
        return out[0] if one else out

    def gradient(self, x, h=1e-6):
        z = self.region.to_unit(np.asarray(x, float))
        n = len(z)
        pts = np.vstack([z + h * np.eye(n)[k] * s for k in range(n) for s in (1, -1)])
        T = self._predict_ensemble(self.ensemble, pts).reshape(n, 2, -1)
        G = ((T[:, 0] - T[:, 1]) / (2 * h)).T * (2.0 / self.region.width)[None, :]
        return G[0] if self._single else self.basis.components.T @ G
