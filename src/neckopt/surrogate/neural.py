"""Feed-forward neural-network ensembles (scikit-learn MLPRegressor), as LS-OPT's FFNN
ensembles: several networks from different seeded starts, averaged; normalised inputs and
standardised outputs; histories through a reduced basis.  Leave-one-out residuals come from
explicit refits (no closed form exists): N more ensemble fits, so only with ``loo=True``
(otherwise the PRESS diagnostics are NaN)."""

from __future__ import annotations

import numpy as np

from ._common import ScoreSurface


class NeuralSurface(ScoreSurface):
    def __init__(self, seed=0, members: int = 5, hidden=None, energy: float = 0.9999, loo: bool = False):
        self.seed, self.members, self.hidden, self.energy, self.loo = seed, members, hidden, energy, loo

    def _fit_ensemble(self, Z, T):
        from sklearn.neural_network import MLPRegressor

        hidden = self.hidden or (max(4, 2 * Z.shape[1]),)
        mu, sd = T.mean(axis=0), T.std(axis=0)
        sd = np.where(sd > 0, sd, 1.0)
        nets = []
        for k in range(self.members):
            net = MLPRegressor(
                hidden_layer_sizes=hidden,
                activation="tanh",
                solver="lbfgs",
                alpha=1e-4,
                max_iter=2000,
                random_state=self.seed * 1000 + k,
                tol=1e-8,
            )
            target = (T - mu) / sd
            nets.append(net.fit(Z, target[:, 0] if target.shape[1] == 1 else target))
        return nets, mu, sd

    @staticmethod
    def _predict_ensemble(ens, Z):
        nets, mu, sd = ens
        out = np.mean([np.asarray(n.predict(Z)).reshape(len(Z), -1) for n in nets], axis=0)
        return out * sd + mu

    def _fit_scores(self, Z, T):
        import warnings

        from sklearn.exceptions import ConvergenceWarning

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            self.ensemble = self._fit_ensemble(Z, T)
            fitted = self._predict_ensemble(self.ensemble, Z)
            loo = np.full_like(T, np.nan)
            if self.loo:
                for i in range(len(Z)):
                    m = np.arange(len(Z)) != i
                    ens = self._fit_ensemble(Z[m], T[m])
                    loo[i] = T[i] - self._predict_ensemble(ens, Z[i : i + 1])[0]
        return fitted, loo

    def _predict_scores(self, Z):
        return self._predict_ensemble(self.ensemble, Z)

    def gradient(self, x, h=1e-6):
        z = self.region.to_unit(np.asarray(x, float))
        n = len(z)
        pts = np.vstack([z + h * np.eye(n)[k] * s for k in range(n) for s in (1, -1)])
        T = self._predict_ensemble(self.ensemble, pts).reshape(n, 2, -1)
        return self._to_outputs(((T[:, 0] - T[:, 1]) / (2 * h)).T * (2.0 / self.region.width)[None, :])
