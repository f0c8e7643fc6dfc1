"""The shipped head-neck Monte Carlo study (studies/headneck/nic-scatter.yaml): its metamodel's
statistics against Monte Carlo straight through the simulator."""

import numpy as np
import pandas as pd
import pytest

import neckopt
from conftest import STUDIES, variant


@pytest.mark.slow
def test_nic_scatter_on_the_metamodel_agrees_with_monte_carlo_through_the_simulator(tmp_path):
    meta = neckopt.run_study(variant(STUDIES / "headneck" / "nic-scatter.yaml", tmp_path), output=tmp_path / "meta")
    direct = neckopt.run_study(
        variant(
            STUDIES / "headneck" / "nic-scatter.yaml",
            tmp_path,
            name="nic-direct",
            strategy__mode="direct",
            strategy__samples=120,
            strategy__reliability=False,
        ),
        output=tmp_path / "direct",
    )
    assert not meta.failed and not direct.failed and direct.summary["evaluations"] == 120
    a = pd.read_csv(meta.output / "monte_carlo_statistics.csv").set_index("response")
    b = pd.read_csv(direct.output / "monte_carlo_statistics.csv").set_index("response")
    for r in ("passive.nic_max", "active.nic_max"):
        assert abs(a.loc[r, "mean"] - b.loc[r, "mean"]) < 3 * b.loc[r, "std"] / np.sqrt(120), r
        assert a.loc[r, "std"] == pytest.approx(b.loc[r, "std"], rel=0.25), r
    assert a.loc["active.nic_max", "mean"] < a.loc["passive.nic_max", "mean"]  # the reflex lowers NIC
    p = pd.read_csv(meta.output / "monte_carlo_probabilities.csv").set_index("constraint")
    assert p.loc["passive_nic", "mc_ci_high"] < 1e-4 and isinstance(p.loc["passive_nic", "error"], str)
    ten = p.loc["passive_nic_10"]
    assert ten["is_ci_low"] <= ten["mc_ci_high"] and ten["mc_ci_low"] <= ten["is_ci_high"]
    d = pd.read_csv(direct.output / "monte_carlo_probabilities.csv").set_index("constraint").loc["passive_nic_10"]
    assert d["mc_ci_low"] <= ten["mc_probability"] <= d["mc_ci_high"]  # 120 runs: a wide interval
    share = pd.read_csv(meta.output / "monte_carlo_contribution.csv").set_index(["response", "parameter"])
    assert share.loc[("passive.nic_max", "peak"), "S1"] > 0.9  # the pulse drives NIC
