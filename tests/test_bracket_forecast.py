"""The forecast of a bracket (analysis.fields.bracket_forecast): how far its two starts are
from agreeing and the time they would need, from synthetic relaxations with correlated
noise whose answer is known, from committed checkpoints and in the report's rows."""

import json
import math
import shutil

import numpy as np
import pytest
import xarray as xr

from analysis.campaign.progress import checkpoint_forecast, checkpoint_ordering, format_ordering
from analysis.dem.checkpoint import encode_state
from analysis.fields import bracket_forecast as bf
from analysis.fields.correlation import pooled_inefficiency
from analysis.fields.ordering import PERSISTENCE
from analysis.fields.steady_state import ONE_SIDED, STEADY, certify_bracket
from analysis.report.headline import CERTIFIED, NOT_CERTIFIED, certification_rows

SEGMENT = 10.0


def ar1(rng, n, a, sd):
    """AR(1) noise of coefficient ``a`` and stationary standard deviation ``sd``."""
    x = np.empty(n)
    x[0] = rng.normal(0, sd)
    innovation = sd * math.sqrt(1 - a * a)
    for i in range(1, n):
        x[i] = a * x[i - 1] + rng.normal(0, innovation)
    return x


def relaxing_pair(rng, n=150, final=(12.0, 12.0), amplitude=(0.4, -2.0), tau=800.0,
                  a=0.8, sd=0.03):
    """Two starts' Δy relaxing as final + amplitude e^{−t/τ} with AR(1) segment noise."""
    t = SEGMENT * np.arange(1, n + 1)
    series = [f + A * np.exp(-(t - t[0]) / tau) + ar1(rng, n, a, sd)
              for f, A in zip(final, amplitude)]
    return t, series


def test_time_to_agreement_of_a_common_relaxation():
    """Gap 2.4 e^{−t/800}: the forecast time to the threshold is τ ln(2.4/G*), the present
    rate's time shorter (a line undershoots a decelerating approach)."""
    errors, at_rate, to_agree = [], [], []
    for seed in range(20):
        t, (high, low) = relaxing_pair(np.random.default_rng(seed))
        result = bf.forecast(t, high, low, window=6, separation_precision=0.05)
        assert result.outlook == bf.CLOSING and result.upper == 0
        true_end = 800.0 * math.log(2.4 / result.threshold)
        errors.append(result.total_time_to_agree() / (t[0] + true_end) - 1)
        at_rate.append(result.time_at_present_rate)
        to_agree.append(result.time_to_agree)
        assert abs(result.relaxation_time - 800) < 3 * result.relaxation_time_error + 1e-9
    assert abs(np.median(errors)) < 0.1, errors
    # the line through the last segments undershoots a decelerating approach (up to its noise)
    assert np.median(at_rate) < np.median(to_agree)


def test_starts_that_level_off_apart_are_not_forecast_to_agree():
    """Two states 0.8 d apart, reached with τ = 200 over 1500: the gap levels off."""
    t, (high, low) = relaxing_pair(np.random.default_rng(1), final=(12.5, 11.7), tau=200.0)
    result = bf.forecast(t, high, low, window=6, separation_precision=0.05)
    assert result.outlook == bf.LEVELLING_OFF
    assert abs(result.free_asymptote - 0.8) < 3 * result.free_asymptote_error
    assert "levels off" in result.summary()


def test_a_truly_closing_gap_is_rarely_called_levelling_off():
    """G_∞ = 0, the gap still open after 1000 (d/g)^½ (τ = 800) with AR(1) noise a = 0.9:
    the correlated errors keep the false 'levelling_off' rare (2.5 % expected at 2σ; 2 of
    these 100 draws); with the least-squares errors alone (independent residuals assumed)
    13 of them would be flagged."""
    outlooks = []
    for seed in range(100):
        t, (high, low) = relaxing_pair(np.random.default_rng(100 + seed), n=100, a=0.9, sd=0.05)
        outlooks.append(bf.forecast(t, high, low, window=6, separation_precision=0.05).outlook)
    assert set(outlooks) <= {bf.CLOSING, bf.LEVELLING_OFF}
    assert outlooks.count(bf.LEVELLING_OFF) <= 6


def test_agreed_and_not_closing():
    rng = np.random.default_rng(7)
    t, (high, low) = relaxing_pair(rng, amplitude=(0.0, 0.0))
    agreed = bf.forecast(t, high + 0.01, low, window=6, separation_precision=0.05)
    assert agreed.outlook == bf.AGREED and agreed.time_to_agree == 0.0
    t, (high, low) = relaxing_pair(rng, amplitude=(0.0, 0.0))
    apart = bf.forecast(t, high + 1.0 + 0.001 * t, low, window=6, separation_precision=0.05)
    assert apart.outlook == bf.NOT_CLOSING and math.isinf(apart.time_to_agree)
    with pytest.raises(ValueError, match="differ in length"):
        bf.forecast(t, high[:-1], low, window=6, separation_precision=0.05)


def test_noise_floor_and_threshold_are_those_of_certify_bracket():
    """The forecast's window errors are certify_bracket's (same window, same pooled
    inefficiency), the order of the starts by their first Δy."""
    t, (high, low) = relaxing_pair(np.random.default_rng(3), amplitude=(0.3, -0.3), tau=100.0)
    profiles = np.full((len(t), 5), 0.5)
    verdict = certify_bracket(profiles, low, profiles, high, window=12,
                              inefficiency=pooled_inefficiency([low, high]))
    result = bf.forecast(t, low, high, window=12, separation_precision=0.05)
    assert result.upper == 1
    assert result.noise_floor == pytest.approx(verdict.separation_error[::-1])
    assert result.threshold == pytest.approx(max(0.05, 3.0 * math.hypot(*verdict.separation_error)))
    assert (result.outlook == bf.AGREED) == (verdict.separation_z <= 3.0
                                             or abs(result.gap) <= 0.05)


def write_committed(directory, separations, generation=3, phase="equilibration", layering=None):
    """A checkpoint folder as analysis.dem.checkpoint commits it (state.json + npz): while
    the start equilibrates (its running record) or once it is in production (the
    equilibration's result, as analysis.dem.equilibration returns it), or ``spinup``: one
    written before the first segment of equilibration is recorded (its equilibration None);
    ``layering``: ψ_y per segment (none recorded if None)."""
    directory.mkdir(parents=True)
    arrays = {}
    if phase == "spinup":  # a checkpoint before the first segment's record
        phase, equilibration = "equilibration", None
    elif phase == "equilibration":
        equilibration = {"separations": list(separations),
                         "profiles": np.zeros((len(separations), 3)),
                         "bracket": {"bracket_window": 6}}
        if layering is not None:
            equilibration["ordering"] = [{"layering_amplitude": float(a), "bond_order": 0.15}
                                         for a in layering]
    else:
        equilibration = {"status": "steady", "equilibration_separation": np.asarray(separations),
                         "bracket_window": 6, "bracket_agree": True}
        if layering is not None:
            equilibration["equilibration_layering_amplitude"] = np.asarray(layering, dtype=float)
    state = encode_state({"phase": phase, "equilibration": equilibration}, arrays)
    np.savez(directory / f"state-{generation}.npz", **arrays)
    (directory / "state.json").write_text(json.dumps(
        {"format": "analysis.dem.checkpoint", "version": 1, "generation": generation,
         "state": state}))


def test_forecast_from_a_running_bracket_s_checkpoints(tmp_path):
    t, (high, low) = relaxing_pair(np.random.default_rng(5))
    config = {"bracket": {"starts": ["heavy_on_bottom_flowing", "predicted_above"],
                          "separation_precision": 0.05},
              "protocol": {"segment_time": SEGMENT, "steady_window": 6}}
    write_committed(tmp_path / "heavy_on_bottom_flowing", high)
    assert checkpoint_forecast(tmp_path, config) is None  # one start has not committed yet
    write_committed(tmp_path / "predicted_above", [], phase="spinup")
    assert checkpoint_forecast(tmp_path, config) is None  # one has no segment recorded yet
    shutil.rmtree(tmp_path / "predicted_above")
    write_committed(tmp_path / "predicted_above", np.append(low, 11.0))  # one segment ahead
    from_files = checkpoint_forecast(tmp_path, config)
    direct = bf.forecast(t, high, low, window=6, separation_precision=0.05)
    assert from_files == direct
    for start, values in (("heavy_on_bottom_flowing", high), ("predicted_above", low)):
        shutil.rmtree(tmp_path / start)  # both starts ended their equilibration: production
        write_committed(tmp_path / start, values, generation=4, phase="production")
    assert checkpoint_forecast(tmp_path, config) == direct


def test_the_checkpoints_say_whether_each_start_has_ordered(tmp_path):
    """A start whose ψ_y climbs from the disordered 0.2 to the planes' 0.6 at segment 40 is
    ``ordered`` from that segment's time on; one that stays near 0.2 is ``disordered``;
    a checkpoint without ψ_y records is ``not_measured``; the same from a start in
    production (its equilibration's result)."""
    rng = np.random.default_rng(3)
    t, (high, low) = relaxing_pair(rng)
    disordered = 0.2 + 0.02 * rng.standard_normal(t.size)
    ordering = disordered.copy()
    ordering[39:] = 0.6 + 0.02 * rng.standard_normal(t.size - 39)
    config = {"bracket": {"starts": ["heavy_on_bottom_flowing", "predicted_above"]},
              "protocol": {"segment_time": SEGMENT}}
    write_committed(tmp_path / "heavy_on_bottom_flowing", high, layering=disordered)
    write_committed(tmp_path / "predicted_above", low, layering=ordering)
    result = checkpoint_ordering(tmp_path, config)
    assert result["heavy_on_bottom_flowing"][0] == "disordered"
    assert result["heavy_on_bottom_flowing"][2] == pytest.approx(disordered.max())
    status, onset, largest = result["predicted_above"]
    # the onset is the first record of the first run of PERSISTENCE whose median is above
    # the threshold: at most half a run before the true one
    assert status == "ordered"
    assert 40 * SEGMENT - (PERSISTENCE // 2) * SEGMENT <= onset <= 40 * SEGMENT
    assert largest == pytest.approx(ordering.max())
    text = format_ordering(result)
    assert "predicted_above ordered since t = " in text and "threshold 0.35" in text
    shutil.rmtree(tmp_path / "predicted_above")
    write_committed(tmp_path / "predicted_above", low, phase="production", layering=ordering)
    assert checkpoint_ordering(tmp_path, config)["predicted_above"][:2] == (status, onset)
    shutil.rmtree(tmp_path / "heavy_on_bottom_flowing")
    write_committed(tmp_path / "heavy_on_bottom_flowing", high)
    assert checkpoint_ordering(tmp_path, config)["heavy_on_bottom_flowing"][0] == "not_measured"
    assert "heavy_on_bottom_flowing not measured" in format_ordering(
        checkpoint_ordering(tmp_path, config))
    shutil.rmtree(tmp_path / "heavy_on_bottom_flowing")
    write_committed(tmp_path / "heavy_on_bottom_flowing", [], phase="spinup")
    assert checkpoint_ordering(tmp_path, config)["heavy_on_bottom_flowing"][0] == "not_measured"


def bracket_fields(high, low, t, status):
    """The bracket part of a mixture's fields file (analysis.dem.bracket.bracket_dataset),
    the second start one segment shorter (NaN padded)."""
    low = np.append(low[:-1], np.nan)
    ds = xr.Dataset({"bracket_separation": (("start", "bracket_segment"), np.vstack([high, low]))},
                    coords={"bracket_segment_time": ("bracket_segment", t)})
    ds.attrs.update(case="theta25_mH3_fT0.5", certification="bracket", steady_state_status=status,
                    bracket_starts="heavy_on_bottom_flowing, predicted_above",
                    bracket_separation_precision=0.05, bracket_window=6,
                    bracket_separation=np.array([high[-1], low[-2]]),
                    bracket_separation_error=np.array([0.01, 0.01]),
                    bracket_bracketed=1, protocol_max_equilibration_time=float(t[-1]))
    return ds


def test_the_headline_says_certified_or_how_far_from_it():
    rng = np.random.default_rng(11)
    t, (high, low) = relaxing_pair(rng)
    apart = bracket_fields(high, low, t, ONE_SIDED)
    t, (high, low) = relaxing_pair(rng, amplitude=(0.0, 0.0))
    together = bracket_fields(high, low, t, STEADY)
    plain = xr.Dataset(attrs={"case": "theta25_mH3_fT0.5", "certification": "single"})
    rows = certification_rows([apart, together, plain])
    assert [r["verdict"] for r in rows] == [NOT_CERTIFIED, CERTIFIED]
    expected = bf.forecast(t[:-1], *apart["bracket_separation"].values[:, :-1], window=6,
                           separation_precision=0.05)
    assert f"{expected.time_to_agree:.0f} more" in rows[0]["note"]
    assert rows[0]["key"] == "certification/theta25_mH3_fT0.5"


def test_the_forecast_command_reads_a_scene_s_checkpoints(tmp_path, capsys):
    """``python -m analysis.campaign forecast``: the canonical mixture of the reference
    mixture scene, from checkpoints laid out as its DEM job writes them."""
    from pathlib import Path

    from analysis.campaign.adopt import effective_case_configs
    from analysis.campaign.cli import main
    from analysis.campaign.config import get_scene, load_config

    config_file = Path(__file__).resolve().parents[1] / "config.yaml"
    _, scene = get_scene(load_config(config_file), "reference_mixtures")
    # a published (adopted) mixture: its checkpoints are those of the starts it ran with
    configs, adopted = effective_case_configs(scene)
    name = "theta25_mH3_fT0.5"
    assert name in adopted["mixture"]
    case = configs["mixture"][name]
    args = ["--config", str(config_file), "forecast", "--scene", "reference_mixtures",
            "--results", str(tmp_path)]
    assert main(args) == 0
    assert "no bracketed mixture" in capsys.readouterr().out
    t, series = relaxing_pair(np.random.default_rng(2))
    for start, values in zip(case["bracket"]["starts"], series):
        write_committed(tmp_path / "reference_mixtures" / "checkpoints" / "mixture" / name / start,
                        values, layering=np.full(values.size, 0.2))
    assert main(args) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{name} (closing): gap")
    first = case["bracket"]["starts"][0]
    assert f"ordering (threshold 0.35): {first} disordered (ψ_y ≤ 0.20)" in out
    assert f"within its {case['protocol']['max_equilibration_time']:.0f} (d/g)^½" in out


def test_a_gap_that_has_not_moved_gives_no_relaxation_time():
    """Two starts 0.5 d apart that have not moved (noise only): the relaxation fit's τ is
    undetermined (its error exceeds it, or it fails), and the summary says so rather than
    printing a τ of 10⁹ and an agreement time to match."""
    checked = 0
    for seed in range(6):
        rng = np.random.default_rng(seed)
        t = 10.0 * np.arange(1, 61)
        high = 12.9 + 0.03 * rng.normal(size=t.size)
        low = 12.4 + 0.03 * rng.normal(size=t.size)
        result = bf.forecast(t, high, low, window=6, separation_precision=0.05)
        assert result.outlook != bf.AGREED
        if result.outlook != bf.NOT_CLOSING:
            checked += 1
            assert not result.relaxation_determined()
            assert "τ not determined yet" in result.summary() and "t ≈" not in result.summary()
    assert checked >= 3


def test_crossed_starts_are_told_apart_and_never_given_a_negative_time():
    """The start that began above ends below the other (the m_H 1.5 pair at t = 1700: gap
    −0.15 d, whose present-rate time read '−2028 more'): the forecast says ``crossed``,
    with no relaxation numbers, and its time is that of |G| at the present rate — infinite
    for a gap that holds, the known answer for one that closes."""
    rng = np.random.default_rng(11)
    t = SEGMENT * np.arange(1, 181)
    # over relaxes from 13.0 to 11.8, under from 11.0 to 12.0 (τ = 150): they cross, then hold
    over = 11.8 + 1.2 * np.exp(-(t - t[0]) / 150.0) + ar1(rng, t.size, 0.6, 0.02)
    under = 12.0 - 1.0 * np.exp(-(t - t[0]) / 150.0) + ar1(rng, t.size, 0.6, 0.02)
    held = bf.forecast(t, over, under, window=12, separation_precision=0.05)
    assert held.outlook == bf.CROSSED and held.upper == 0 and held.gap < -held.threshold
    assert math.isnan(held.relaxation_time) and not held.relaxation_determined()
    assert held.time_at_present_rate > 0 and held.time_to_agree == held.time_at_present_rate
    assert "crossed" in held.summary() and "τ" not in held.summary()
    # a crossed gap closing at 0.001 d per (d/g)^½ over its last 40 segments: the time to
    # the threshold is (|G| − G*)/0.001 (its own noise allowing)
    closing_times, expected = [], []
    for seed in range(20):
        rng = np.random.default_rng(200 + seed)
        t = SEGMENT * np.arange(1, 101)
        gap = np.where(t < 600, 1.0 - 3e-3 * t, -0.8 + 0.001 * (t - 600))
        low = 12.0 + ar1(rng, t.size, 0.5, 0.01)
        high = low + gap + ar1(rng, t.size, 0.5, 0.01)
        result = bf.forecast(t, high, low, window=6, separation_precision=0.05)
        assert result.outlook == bf.CROSSED
        assert abs(result.closing_rate - 0.001) < 3 * result.closing_rate_error + 1e-4
        closing_times.append(result.time_at_present_rate)
        expected.append((abs(result.gap) - result.threshold) / 0.001)
        assert "crossed" in result.summary() and f"t ≈ {result.total_time_to_agree():.0f}" \
            in result.summary()
    assert abs(np.median(np.array(closing_times) / np.array(expected)) - 1) < 0.15


def test_the_forecast_command_does_not_advise_a_new_pair_for_crossed_starts():
    """A straddle test that misses a start advises a new pair, unless the forecast says the
    starts have crossed (the steady state then lies within their wander)."""
    from analysis.campaign.progress import format_forecasts
    rng = np.random.default_rng(11)
    t = SEGMENT * np.arange(1, 181)
    over = 11.8 + 1.2 * np.exp(-(t - t[0]) / 150.0) + ar1(rng, t.size, 0.6, 0.02)
    under = 12.0 - 1.0 * np.exp(-(t - t[0]) / 150.0) + ar1(rng, t.size, 0.6, 0.02)
    crossed = bf.forecast(t, over, under, window=12, separation_precision=0.05)
    t, (high, low) = relaxing_pair(np.random.default_rng(3))
    closing = bf.forecast(t, high, low, window=6, separation_precision=0.05)
    assert (crossed.outlook, closing.outlook) == (bf.CROSSED, bf.CLOSING)
    missing = {"bracket_start_offset_z": (3.4, -1.1), "bracket_missing_start": "below"}
    text = {k: format_forecasts({"m": (f, 3200.0, {}, missing)})
            for k, f in (("crossed", crossed), ("closing", closing))}
    assert "retarget" in text["closing"] and "have crossed" not in text["closing"]
    assert "retarget" not in text["crossed"] and "have crossed" in text["crossed"]
