"""Which parameters the data determine (issue #21 item 2, the report part): interval widths,
the weakest direction of the scaled Jacobian, and the objective's profile over the runs."""

import numpy as np
import pandas as pd
import pytest

from neckopt.analysis import confidence_intervals, identifiability_table, objective_profiles


def _calibration(J, noise=0.01, seed=0):
    rng = np.random.default_rng(seed)
    r = noise * rng.standard_normal(len(J))
    return confidence_intervals(np.array([0.5, 0.5, 0.5]), r, J, ["a", "b", "c"])


def test_a_parameter_the_residuals_barely_see_is_not_determined_and_leads_the_weakest_direction():
    t = np.linspace(0, 1, 200)
    J = np.column_stack([np.sin(6 * t), np.cos(3 * t), 1e-3 * t])  # c hardly moves the curves
    ident = identifiability_table(_calibration(J), J, [0, 0, 0], [1, 1, 1])
    assert list(ident["determined"]) == [True, True, False]
    assert ident["weakest_direction"].iloc[2] == pytest.approx(1.0, abs=1e-3)
    s = np.linalg.svd(J, compute_uv=False)
    assert ident["condition_number"].iloc[0] == pytest.approx(s[0] / s[-1], rel=1e-9)


def test_two_parameters_that_act_only_through_their_sum_share_the_weakest_direction():
    # r depends on a + b: the undetermined combination is (1, -1)/sqrt(2), whatever the scaling
    # once both have the same range (a closed form of the SVD of two equal columns)
    t = np.linspace(0, 1, 100)
    g = np.exp(-t)
    J = np.column_stack([g, g * (1 + 1e-9), np.sin(5 * t)])
    ident = identifiability_table(_calibration(J), J, [0, 0, 0], [2, 2, 2])
    v = ident["weakest_direction"].to_numpy()
    np.testing.assert_allclose(np.abs(v), [2**-0.5, 2**-0.5, 0.0], atol=1e-6)
    assert v[0] * v[1] < 0
    assert not ident["determined"].iloc[0] and not ident["determined"].iloc[1] and ident["determined"].iloc[2]


def test_the_profile_is_the_lowest_objective_per_bin_and_flat_along_a_parameter_that_does_not_matter():
    rng = np.random.default_rng(1)
    X = rng.random((400, 2))
    runs = pd.DataFrame(
        {"x": X[:, 0], "y": X[:, 1], "objective": (X[:, 0] - 0.3) ** 2, "status": "ok", "violation": np.nan}
    )
    runs.loc[0, "status"] = "failed"
    runs.loc[0, "objective"] = -100.0  # a failed run does not count
    prof = objective_profiles(runs, ["x", "y"], [0, 0], [1, 1], bins=10)
    px, py = prof[prof["parameter"] == "x"], prof[prof["parameter"] == "y"]
    assert px["bin_lower"].iloc[int(np.argmin(px["best_objective"]))] == pytest.approx(0.3)
    ok = runs[runs["status"] == "ok"]
    for _, row in px.iterrows():  # the minimum of the runs in the bin
        sel = ok[(ok["x"] >= row["bin_lower"]) & (ok["x"] < row["bin_upper"])]
        assert row["best_objective"] == pytest.approx(sel["objective"].min()) and row["runs"] == len(sel)
    assert py["best_objective"].max() - py["best_objective"].min() < 1e-3  # y does not matter
    assert px["best_objective"].max() > 0.2
