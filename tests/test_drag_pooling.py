"""Pooling tracer cases over independent scenes and the bend test of eq. (3.28)
(analysis.fits.drag_pooling): synthetic runs with a known drag coefficient and a known bend."""

import math

import numpy as np
import pytest

from analysis.fits.drag_pooling import bend_verdict, line_excess, pool

THETA = 28.0
COS = math.cos(math.radians(THETA))


def case(rng, n_runs, mass_ratio, c=3.0, excess=0.0, spread=1.0):
    """A tracer case as tracer_case_point reports it: n runs of η v drawn around the line
    (m_H − 1) cos θ / (c π) plus ``excess``, and the mean and standard error of the runs."""
    net = (mass_ratio - 1.0) * COS
    runs = net / (c * math.pi) + excess + spread * rng.standard_normal(n_runs)
    point = {"theta_deg": THETA, "mass_ratio": mass_ratio, "tracer_height": 10.0,
             "n_runs": n_runs, "net_force": net, "eta_v": float(runs.mean()),
             "eta_v_stderr": float(runs.std(ddof=1) / math.sqrt(n_runs))}
    return point, runs


def test_pool_is_the_mean_of_all_runs_and_its_error_covers():
    rng = np.random.default_rng(1)
    a, runs_a = case(rng, 192, 2.0)
    b, runs_b = case(rng, 420, 2.0)
    pooled = pool([a, b])
    assert pooled["n_runs"] == 612
    assert pooled["eta_v"] == pytest.approx(np.concatenate([runs_a, runs_b]).mean(), rel=1e-12)
    # the pooled error is that of the mean of 612 runs of unit spread
    assert pooled["eta_v_stderr"] == pytest.approx(1 / math.sqrt(612), rel=0.1)
    truth = 1.0 * COS / (3.0 * math.pi)
    covered = []
    for _ in range(400):
        p = pool([case(rng, 30, 2.0)[0], case(rng, 70, 2.0)[0]])
        covered.append(abs(p["eta_v"] - truth) <= p["eta_v_stderr"])
    assert 0.62 <= np.mean(covered) <= 0.74  # one standard error covers ≈ 68 %


def test_pool_chi2_sees_seeds_that_sample_different_flows():
    rng = np.random.default_rng(2)
    same = [pool([case(rng, 200, 2.0)[0], case(rng, 200, 2.0)[0]])["chi2"] for _ in range(200)]
    assert np.mean(same) == pytest.approx(1.0, abs=0.3)  # χ² of one degree of freedom
    shifted = pool([case(rng, 200, 2.0)[0], case(rng, 200, 2.0, excess=0.5)[0]])
    assert shifted["chi2"] > 10


def test_pool_refuses_mixed_cases_and_single_runs():
    rng = np.random.default_rng(3)
    with pytest.raises(ValueError, match="different"):
        pool([case(rng, 10, 2.0)[0], case(rng, 10, 20.0)[0]])
    one, _ = case(rng, 10, 2.0)
    with pytest.raises(ValueError, match="two runs"):
        pool([dict(one, n_runs=1)])
    with pytest.raises(ValueError, match="no tracer"):
        pool([])


def test_line_excess_recovers_c_and_a_known_bend():
    rng = np.random.default_rng(4)
    heavy, _ = case(rng, 4000, 20.0, spread=0.1)
    light, _ = case(rng, 4000, 2.0, spread=0.1)
    on_line = line_excess(light, heavy)
    assert abs(on_line["excess"]) < 4 * on_line["excess_stderr"]
    assert on_line["c_heavy"] == pytest.approx(3.0, rel=0.01)
    assert on_line["c_light"] == pytest.approx(3.0, rel=0.1)
    bent, _ = case(rng, 4000, 2.0, excess=0.3, spread=0.1)
    assert line_excess(bent, heavy)["excess"] == pytest.approx(0.3, abs=5 * on_line["excess_stderr"])
    with pytest.raises(ValueError, match="share"):
        line_excess(dict(light, theta_deg=25.0), heavy)


def test_bend_verdict_is_rarely_wrong_on_synthetic_bends():
    """With no bend the verdict never confirms one; with the hypothesised bend present it never
    refutes it; with enough runs it decides."""
    rng = np.random.default_rng(5)
    hypothesised = 0.36
    verdicts = {"none": [], "bent": []}
    for _ in range(300):
        heavy, _ = case(rng, 48, 20.0, spread=0.5)
        for name, excess in (("none", 0.0), ("bent", hypothesised)):
            light, _ = case(rng, 612, 2.0, excess=excess)
            result = line_excess(light, heavy)
            verdicts[name].append(bend_verdict(result["excess"], result["excess_stderr"],
                                               hypothesised)["verdict"])
    assert "confirmed" not in verdicts["none"] and "refuted" not in verdicts["bent"]
    # 612 runs of unit spread (σ_Δ ≈ 0.04): no bend refutes 0.36 at ≥ 5σ nearly always,
    # the bend of that size is confirmed nearly always
    assert verdicts["none"].count("refuted") >= 290
    assert verdicts["bent"].count("confirmed") >= 290
    undecided = bend_verdict(0.13, 0.076, hypothesised)
    assert undecided["verdict"] == "neither"
    assert undecided["excluded_sigma"] == pytest.approx((0.36 - 0.13) / 0.076)
    assert undecided["runs_factor_for_decisive"] == pytest.approx((5 / undecided["excluded_sigma"]) ** 2)


def test_flow_drift_sees_a_flow_that_changes_state_and_not_a_steady_one():
    import xarray as xr

    from analysis.fits.tracer_flow import flow_drift

    rng = np.random.default_rng(6)
    y = np.arange(0.5, 20.5)
    steady = np.outer(np.ones(420), y * 0.45) + 0.1 * rng.standard_normal((420, y.size))
    changed = steady.copy()
    changed[340:] *= 2.0  # the last fifth of the runs in a faster state
    for blocks, expected in ((steady, 0.0), (changed, 1.0)):
        fields = xr.Dataset({"block_velocity_x": (("block", "y"), blocks)}, coords={"y": y})
        drift = flow_drift(fields, 15.5)
        assert drift["height"] == 15.5
        assert drift["largest_departure"] == pytest.approx(expected, abs=0.02)
    assert flow_drift(xr.Dataset({"block_velocity_x": (("block", "y"), changed)},
                                 coords={"y": y}), 15.5)["at_part"] == 9
