"""Bracket starts placed near the steady state: a target Δy/ȳ hit exactly (issue 34).

A bracket certifies a steady state by two starts that approach it from opposite sides
(:mod:`analysis.dem.bracket`).  The time that takes is set by the layer's slowest relaxation
time τ (480–1310 (d/g)^½ at H = 25) and by how far the starts begin from the steady state:
the two close as |Δ₀| e^(−t/τ).  Starts built from the prediction shifted 1 d landed 1.9–3.3 d
from the final Δy (0.4–0.9 d of it from the placement itself), so they needed 2–5 τ.  The
*targeted* starts aim at the steady state itself, on either side by a small relative offset:

* **The estimate.**  The coordinate is the scaled separation r = Δy/ȳ (Δy = ȳ_L − ȳ_H, ȳ
  the mean height of all flowing particles), which the early layer's slow dilation after the
  spin-up (ȳ rises by ~2.7 % over the first few hundred (d/g)^½ at 25°) leaves unchanged.
  The continuum predictor (§3.3, §4.3: :func:`analysis.continuum.predict` with the
  campaign's b, c and the rheology fitted to its own base flows) gives r_pred for the case;
  certified mixtures measured before the run (``target_from``: their fields files, never the
  case itself) give the predictor's miss ρ_k = r_DEM,k / r_pred,k, and the estimate is
  r̂ = r_pred ρ̄ (ρ̄ the mean over those mixtures; 1 without any).  Measured on the three
  certified H = 25 mixtures of ``reference_mixtures`` with the calibrated rheology:
  ρ = 0.9950, 0.9958, 0.9963 (25°/3/0.5, 28°/3/0.5, 25°/3/0.25).
* **The targets.**  ``targeted_over`` aims at r̂ (1 + offset), ``targeted_under`` at
  r̂ (1 − offset): on either side of the estimate by ``target_offset`` (relative).
* **Hitting a target.**  After the light-only spin-up the particles' heights y_k are known.
  The heavy set is drawn from the predicted f(y) shifted by s (heights scaled to the
  prediction's layer: y_k H_pred / (2 ȳ)), exactly n_H particles without replacement with
  probabilities ∝ f (the Gumbel top-k draw: the n_H largest log f_k + G_k, with one fixed
  draw G_k of Gumbel noise), and s is found by bisection so that the drawn set's own
  r = (ȳ_L − ȳ_H)/ȳ at the actual heights equals the target (to one particle's swap).  The
  placement error of the shifted starts (the prediction's heights against the flowing
  layer's) is then gone; what remains, the *landing offset* (the first segment's r against
  the target), is the layer's response to the new masses, and is recorded.
* **Retargeting.**  Where the predictor's miss at a sweep point differs from its
  neighbours' by more than the offset, both starts land on one side of the steady state
  (theta25_mH3_fT0.75: estimate 0.981, the under start began at 0.967 and stayed there) and
  the powered straddle test names the start the pair lacks.  That pair's record
  (:func:`retarget_record`, ``python -m analysis.campaign retarget``) bounds the steady state
  by its start on the missing side and becomes the estimate of a new pair of the same case
  (``bracket.retarget_from``: the folder of the records).
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.continuum import ClippedLinearDrag, predict, read_rheology_file
from analysis.core.contact import PARTICLE_VOLUME
from analysis.fields.bracket_forecast import common_steady_state

#: the repository root: a scene's paths (``target_from``, ``rheology_from``) are relative to it
LOG = logging.getLogger(__name__)
REPOSITORY = Path(__file__).resolve().parents[3]
#: the arrangements of this module: Δy/ȳ aimed above / below the estimate
TARGETED_ARRANGEMENTS = ("targeted_over", "targeted_under")
#: default relative offset of the two targets from the estimate
DEFAULT_TARGET_OFFSET = 0.01
#: range searched for the shift s of the drawn profile, in layer heights (±)
SHIFT_RANGE = 0.5
#: fraction of the prediction's height at either end whose mean slope of logit f extends it
#: beyond the layer (a shifted profile stays graded instead of turning flat)
END_SLOPE_SPAN = 0.1
#: bisection steps on s (the range halves each time: 2⁻⁴⁰ of it, far below one swap)
BISECTION_STEPS = 40


def repository_path(path) -> Path:
    """``path`` itself when absolute, else under :data:`REPOSITORY`."""
    path = Path(path)
    return path if path.is_absolute() else REPOSITORY / path


class TargetError(ValueError):
    """A targeted start cannot be built: a neighbour that is not a certified mixture, a
    target out of reach."""


def scaled_separation(heights: np.ndarray, is_heavy: np.ndarray) -> float:
    """r = (ȳ_L − ȳ_H)/ȳ of particles at ``heights`` (heavy where ``is_heavy``)."""
    heights = np.asarray(heights, dtype=float)
    heavy = np.asarray(is_heavy, dtype=bool)
    return float((heights[~heavy].mean() - heights[heavy].mean()) / heights.mean())


def profile_scaled_separation(y: np.ndarray, heavy_fraction: np.ndarray,
                              density: np.ndarray) -> float:
    """r = (ȳ_L − ȳ_H)/ȳ of a profile: heights ``y``, heavy fraction f(y) and number (or
    packing) density n(y), ȳ_s = ∫ y n_s dy / ∫ n_s dy (trapezoidal)."""
    y = np.asarray(y, dtype=float)
    f = np.asarray(heavy_fraction, dtype=float)
    n = np.asarray(density, dtype=float)

    def mean_height(weights):
        return np.trapezoid(weights * y, y) / np.trapezoid(weights, y)

    return float((mean_height(n * (1 - f)) - mean_height(n * f)) / mean_height(n))


def predicted_layer(theta_deg: float, mass_ratio: float, heavy_fraction: float,
                    nominal_height: float, nominal_packing_fraction: float, b: float,
                    c: float, rheology):
    """The prediction for a layer of the configured particle count: its height is
    H_pred = H_nominal φ_nominal / φ_pred (φ_pred the predictor's uniform packing fraction
    at θ), found by one refinement from H_nominal."""
    first = predict(theta_deg, mass_ratio, heavy_fraction, nominal_height, b=b, c=c,
                    rheology=rheology, n_points=201)
    phi = float(first["packing_fraction"].mean())
    height = nominal_height * nominal_packing_fraction / phi
    return predict(theta_deg, mass_ratio, heavy_fraction, height, b=b, c=c,
                   rheology=rheology, n_points=1001)


def predicted_ratio(prediction) -> float:
    """r of a prediction (:func:`profile_scaled_separation`)."""
    return profile_scaled_separation(prediction["y"].values,
                                     prediction["heavy_fraction"].values,
                                     prediction["packing_fraction"].values)


@dataclass
class Neighbour:
    """A certified mixture measured before the run: its point, its r and the prediction's."""

    path: str
    theta_deg: float
    mass_ratio: float
    heavy_fraction: float
    measured_ratio: float
    predicted_ratio: float

    @property
    def miss(self) -> float:
        return self.measured_ratio / self.predicted_ratio


def read_neighbour(path, b: float, c: float, rheology,
                   nominal_packing_fraction: float) -> Neighbour:
    """A certified bracketed mixture's r (the mean over both starts of Δy/ȳ over the last
    ``bracket_window`` segments, the window its certificate was judged on) and the
    prediction's r at its point; refused unless it was certified (``steady``)."""
    path = repository_path(path)
    if not path.exists():
        raise TargetError(f"target_from: {path} does not exist")
    with xr.open_dataset(path) as ds:
        attrs = dict(ds.attrs)
        if attrs.get("steady_state_status") != "steady" or "bracket_window" not in attrs:
            raise TargetError(f"target_from: {path} is not a certified bracketed mixture "
                              f"(status {attrs.get('steady_state_status')!r}); only certified "
                              "mixtures measure the predictor's miss")
        window = int(attrs["bracket_window"])
        ratios = []
        for k in range(ds.sizes["start"]):
            s = ds["bracket_separation"].values[k]
            h = ds["bracket_mean_height"].values[k]
            keep = np.isfinite(s) & np.isfinite(h)
            ratios.append(float(np.mean(s[keep][-window:] / h[keep][-window:])))
    n_flow = float(attrs["n_flowing_particles"])
    nominal_height = n_flow * PARTICLE_VOLUME / (
        nominal_packing_fraction * float(attrs["length_x"]) * float(attrs["length_z"]))
    prediction = predicted_layer(float(attrs["theta_deg"]), float(attrs["mass_ratio"]),
                                 float(attrs["heavy_fraction_total"]), nominal_height,
                                 nominal_packing_fraction, b, c, rheology)
    return Neighbour(str(path), float(attrs["theta_deg"]), float(attrs["mass_ratio"]),
                     float(attrs["heavy_fraction_total"]), float(np.mean(ratios)),
                     predicted_ratio(prediction))


@dataclass
class Estimate:
    """r̂ = r_pred ρ̄ of a case and what it rests on (``retarget``: the record of the case's
    own earlier pair that replaced the neighbours' miss, :func:`retarget_estimate`)."""

    predicted_ratio: float
    miss: float
    miss_spread: float
    neighbours: list
    prediction: object
    retarget: str = ""
    along: str = ""

    @property
    def ratio(self) -> float:
        return self.predicted_ratio * self.miss

    def target(self, arrangement: str, offset: float) -> float:
        sign = {"targeted_over": 1.0, "targeted_under": -1.0}[arrangement]
        return self.ratio * (1.0 + sign * offset)

    def attributes(self) -> dict:
        return {"target_predicted_ratio": self.predicted_ratio, "target_miss": self.miss,
                "target_miss_spread": self.miss_spread, "target_ratio": self.ratio,
                "target_neighbours": ", ".join(Path(n.path).parent.name or n.path
                                               for n in self.neighbours),
                "target_neighbour_misses": np.array([n.miss for n in self.neighbours]),
                **({"target_retarget": self.retarget} if self.retarget else {}),
                **({"target_along": self.along} if self.along else {})}


def case_model(case):
    """(b, c, rheology) of a targeted case's prediction: its ``warm_start_b``; the fitted
    c(φ) ``warm_start_c_of_phi`` (:class:`analysis.continuum.ClippedLinearDrag`) or
    ``warm_start_c``; the fitted rheology ``warm_start_rheology`` or table 2 (None)."""
    c = case.warm_start_c
    if case.warm_start_c_of_phi:
        c = ClippedLinearDrag(**case.warm_start_c_of_phi)
    rheology = (read_rheology_file(repository_path(case.warm_start_rheology))
                if case.warm_start_rheology else None)
    return case.warm_start_b, c, rheology


def case_prediction(case):
    """The prediction of a targeted case (:func:`predicted_layer` with :func:`case_model`)."""
    b, c, rheology = case_model(case)
    return predicted_layer(case.theta_deg, case.mass_ratio, case.heavy_fraction, case.height,
                           case.protocol.nominal_packing_fraction, b, c, rheology)


#: the sweep variables along which the neighbours' misses may be fitted (``target_along``)
SWEEP_VARIABLES = ("theta_deg", "mass_ratio", "heavy_fraction")


def combined_miss(neighbours: list[Neighbour], along: str | None = None,
                  at: float = math.nan) -> tuple[float, float]:
    """(ρ̂, spread) of the neighbours' misses ρ_k = r_DEM,k / r_pred,k: their mean and
    standard deviation; with ``along`` (one of :data:`SWEEP_VARIABLES`) the least-squares
    line ρ = α + β x through (x_k, ρ_k), x the neighbours' value of that variable, at x =
    ``at``, and the standard error of that line there (NaN without a residual degree of
    freedom).  A sweep point whose miss differs from the others' (f_T 0.75: 0.985 against
    0.997–1.001) shifts the mean by a fraction of it, the line by all of it where the
    neighbours span the variable.  The spread (``target_miss_spread``) is the misses'
    scatter for the mean, the line's standard error for ``along``; neither counts the
    neighbours' own measurement errors (with one neighbour at a value, the line passes
    through it).  Refused (:class:`TargetError`) with fewer than two distinct values of
    ``along``.  No neighbour: (1, NaN)."""
    if not neighbours:
        return 1.0, math.nan
    misses = np.array([n.miss for n in neighbours])
    if along is None:
        return float(misses.mean()), float(misses.std(ddof=1)) if misses.size > 1 else math.nan
    if along not in SWEEP_VARIABLES:
        raise TargetError(f"target_along: {along!r} is not one of {SWEEP_VARIABLES}")
    x = np.array([getattr(n, along) for n in neighbours], dtype=float)
    if np.unique(x).size < 2:
        raise TargetError(f"target_along: {along}: the neighbours of target_from have one "
                          f"value ({sorted(set(x.tolist()))}); a line needs two")
    design = np.stack([np.ones_like(x), x - x.mean()], axis=1)
    coefficients, *_ = np.linalg.lstsq(design, misses, rcond=None)
    point = np.array([1.0, float(at) - x.mean()])
    value = float(point @ coefficients)
    freedom = x.size - 2
    if freedom < 1:
        return value, math.nan
    residuals = misses - design @ coefficients
    covariance = float(residuals @ residuals) / freedom * np.linalg.inv(design.T @ design)
    return value, math.sqrt(float(point @ covariance @ point))


def estimate(case, neighbours: list[str], retarget: str | None = None,
             along: str | None = None) -> Estimate:
    """The estimate r̂ of ``case`` (a :class:`analysis.dem.case.ChuteCase`): its prediction
    (:func:`case_prediction`) corrected by the predictor's miss over the certified
    ``neighbours`` (their fields files), each predicted with the same b, c and rheology: their
    mean, or with ``along`` their line along that sweep variable at the case's value
    (:func:`combined_miss`); with ``retarget`` (a record of :func:`retarget_record`) the
    estimate of that record instead."""
    if retarget:
        return retarget_estimate(case, retarget)
    b, c, rheology = case_model(case)
    phi_nominal = case.protocol.nominal_packing_fraction
    prediction = case_prediction(case)
    found = [read_neighbour(p, b, c, rheology, phi_nominal) for p in neighbours]
    miss, spread = combined_miss(found, along, getattr(case, along) if along else math.nan)
    return Estimate(predicted_ratio(prediction), miss, spread, found, prediction,
                    along=along or "")


# ------------------------------------------------------------------ retargeting
#: the format name of a retarget record (:func:`retarget_record`)
RETARGET_FORMAT = "granular-segregation retarget record"
#: the case settings a retarget record must share with the case that reads it
RETARGET_POINT = ("theta_deg", "mass_ratio", "heavy_fraction")


def _record_header(config: dict) -> dict:
    """What every retarget record says of its case: the format, the case and its point, the
    seed, box, layer height and segment time."""
    return {"format": RETARGET_FORMAT, "case": config["name"],
            **{key: float(config["case"][key]) for key in RETARGET_POINT},
            "seed": int(config["seed"]), "box": dict(config["box"]),
            "height": float(config["height"]),
            "segment_time": float(config["protocol"]["segment_time"])}


def retarget_record(config: dict, states: dict[str, dict], straddle_segments: int) -> dict:
    """The record of a targeted pair that could not straddle its steady state, and the
    estimate of the steady state it gives for a new pair of the same case.

    The powered straddle test (:func:`analysis.fields.steady_state.straddle`) names the start
    a pair lacks: ``below`` when no start is shown to rise toward the steady state S (the
    start meant to lie below it began at S or above), ``above`` when none is shown to descend.
    Each start relaxes toward S monotonically, so S lies at or beyond the start on the
    missing side: for ``below``, S ≤ the lower start's current value (its mean Δy/ȳ over its
    last max(window, ``straddle_segments``) segments, the span the test compares with), for
    ``above``, S ≥ the higher one's.  That value is the new estimate r̂; a new pair aimed at
    r̂ (1 ± offset) then has one start on each side, whatever the predictor's miss at this
    point (the reason the first pair failed: a sweep point whose miss differs from its
    certified neighbours').  The verdict itself is the coordinator's, read from the start's
    last committed checkpoint (``states``: {start: committed state}); a pair whose verdict
    names no missing start (``none``: it straddles, or ``both``: neither start moved) or was
    never judged is refused — nothing to retarget, or no side to trust.
    """
    starts = list(config["bracket"]["starts"])
    if sorted(starts) != sorted(TARGETED_ARRANGEMENTS):
        raise TargetError(f"{config['name']}: only a pair of targeted starts is retargeted "
                          f"(starts {starts})")
    missing_starts, summaries = set(), {}
    for start in starts:
        state = states.get(start)
        if state is None or "separations" not in (state.get("equilibration") or {}):
            raise TargetError(f"{config['name']}: start {start} has no equilibration record "
                              "in its checkpoint (not started, or already in production)")
        equilibration = state["equilibration"]
        verdict = equilibration.get("bracket") or {}
        if "bracket_missing_start" not in verdict:
            raise TargetError(f"{config['name']}: start {start} was never judged by the "
                              "powered straddle test (too few segments, or not the power rule)")
        missing_starts.add(verdict["bracket_missing_start"])
        ratios = (np.asarray(equilibration["separations"], dtype=float)
                  / np.asarray(equilibration["mean_heights"], dtype=float))
        window = int(verdict["bracket_window"])
        last = max(window, straddle_segments)
        index = starts.index(start)
        summaries[start] = {
            "segments": int(ratios.size),
            # None (JSON null) where the checkpoint does not say
            "wall_seconds": _number_or_none(state.get("wall_seconds")),
            "target_ratio": _number_or_none((state.get("assignment") or {}).get("target_ratio")),
            "assigned_ratio": _number_or_none((state.get("assignment") or {}).get("assigned_ratio")),
            "first_ratio": float(ratios[:straddle_segments].mean()),
            "current_ratio": float(ratios[-last:].mean()),
            "start_offset": float(verdict["bracket_start_offset"][index]),
            "start_offset_error": float(verdict["bracket_start_offset_error"][index]),
            "start_offset_z": float(verdict["bracket_start_offset_z"][index]),
            "ratio_series": [float(v) for v in ratios],
        }
    if len(missing_starts) != 1:
        raise TargetError(f"{config['name']}: the starts' last verdicts differ "
                          f"({sorted(missing_starts)}); resume the pair until they agree")
    missing = missing_starts.pop()
    if missing not in ("above", "below"):
        raise TargetError(f"{config['name']}: the pair's missing start is {missing!r}: "
                          + ("it straddles its steady state; nothing to retarget"
                             if missing == "none" else
                             "neither start has moved, so neither says where the steady "
                             "state lies; resume it"))
    current = [summaries[s]["current_ratio"] for s in starts]
    estimate_ratio = min(current) if missing == "below" else max(current)
    return {**_record_header(config),
            "straddle_segments": int(straddle_segments), "missing_start": missing,
            "estimate_ratio": float(estimate_ratio), "starts": summaries}


def published_retarget_record(config: dict, fields_path) -> dict:
    """The retarget record of a case from its published, *uncertified* bracket (its fields
    file: a pair that ran to its longest equilibration without a certificate, e.g. under the
    sign rule, whose checkpoints are gone).  The starts' last values bound the steady state
    (each relaxes monotonically toward it); the estimate is the common relaxation fit of both
    r histories over the later two thirds of the run
    (:func:`analysis.fields.bracket_forecast.common_steady_state`), clipped into those bounds.
    A certified case is refused (it has nothing to retarget: it is adopted)."""
    path = repository_path(fields_path)
    if not path.is_file():
        raise TargetError(f"retarget: {path} does not exist")
    with xr.open_dataset(path) as ds:
        attrs = dict(ds.attrs)
        if attrs.get("certification") != "bracket" or "bracket_separation" not in ds:
            raise TargetError(f"retarget: {path} is not a bracketed mixture")
        if attrs.get("steady_state_status") == "steady":
            raise TargetError(f"retarget: {path} is certified; nothing to retarget")
        if attrs.get("case") != config["name"]:
            raise TargetError(f"retarget: {path} is the fields file of {attrs.get('case')!r}, "
                              f"not of {config['name']}")
        separation = np.asarray(ds["bracket_separation"].values, dtype=float)
        heights = np.asarray(ds["bracket_mean_height"].values, dtype=float)
        times = np.asarray(ds["bracket_segment_time"].values, dtype=float)
        starts = [s.strip() for s in str(attrs.get("bracket_starts", "")).split(",")]
    keep = np.all(np.isfinite(separation), axis=0) & np.all(np.isfinite(heights), axis=0)
    ratios = separation[:, keep] / heights[:, keep]
    times = times[keep]
    fit = common_steady_state(times, ratios[0], ratios[1], since=float(times[-1]) / 3.0)
    low, high = fit["bounds"]
    estimate_ratio = min(max(fit["steady"], low), high) if math.isfinite(fit["steady"]) else 0.5 * (low + high)
    summaries = {start: {"segments": int(ratios.shape[1]), "first_ratio": float(r[:20].mean()),
                         "current_ratio": float(r[-6:].mean()),
                         "ratio_series": [float(v) for v in r]}
                 for start, r in zip(starts, ratios)}
    return {**_record_header(config),
            "source": str(fields_path), "source_status": str(attrs.get("steady_state_status")),
            "missing_start": "not tested (published without the powered test)",
            "common_fit": {k: (list(v) if isinstance(v, list) else v) for k, v in fit.items()},
            "estimate_ratio": float(estimate_ratio),
            "equilibration_time": float(times[-1]), "starts": summaries}


def _number_or_none(value) -> float | None:
    return None if value is None or not math.isfinite(float(value)) else float(value)


def read_retarget(path, case) -> dict:
    """The retarget record at ``path`` (from the repository root) for ``case`` (a
    :class:`analysis.dem.case.ChuteCase`); :class:`TargetError` when it is not a record or
    describes another case."""
    path = repository_path(path)
    if not path.is_file():
        raise TargetError(f"retarget: {path} does not exist")
    record = json.loads(path.read_text())
    if record.get("format") != RETARGET_FORMAT:
        raise TargetError(f"retarget: {path} is not a {RETARGET_FORMAT}")
    point = {"theta_deg": case.theta_deg, "mass_ratio": case.mass_ratio,
             "heavy_fraction": case.heavy_fraction}
    problems = [f"{key} {record.get(key)!r} (the case has {value!r})"
                for key, value in point.items()
                if not math.isclose(float(record.get(key, math.nan)), float(value), rel_tol=1e-9)]
    if record.get("case") != case.name:
        problems.insert(0, f"case {record.get('case')!r} (this case is {case.name!r})")
    if problems:
        raise TargetError(f"retarget: {path} describes another case: " + "; ".join(problems))
    return record


def retarget_estimate(case, path) -> Estimate:
    """The estimate of ``case`` from its retarget record at ``path`` (:func:`retarget_record`):
    r̂ the record's, kept beside the case's own prediction (its miss r̂ / r_pred)."""
    record = read_retarget(path, case)
    prediction = case_prediction(case)
    predicted = predicted_ratio(prediction)
    return Estimate(predicted, float(record["estimate_ratio"]) / predicted, float("nan"), [],
                    prediction, retarget=str(path))


def extended_logit(y: np.ndarray, heavy_fraction: np.ndarray):
    """logit f(y) of a profile as a function of height: interpolated inside [y₀, y_end],
    extended linearly beyond it with the mean slope over :data:`END_SLOPE_SPAN` of the
    layer at that end (f clipped to [1e-12, 1 − 1e-12])."""
    y = np.asarray(y, dtype=float)
    f = np.clip(np.asarray(heavy_fraction, dtype=float), 1e-12, 1 - 1e-12)
    values = np.log(f) - np.log1p(-f)
    span = max(END_SLOPE_SPAN * (y[-1] - y[0]), y[1] - y[0])
    low = y <= y[0] + span
    high = y >= y[-1] - span
    slope_low = np.polyfit(y[low], values[low], 1)[0]
    slope_high = np.polyfit(y[high], values[high], 1)[0]

    def logit(x):
        x = np.asarray(x, dtype=float)
        inside = np.interp(x, y, values)
        return np.where(x < y[0], values[0] + slope_low * (x - y[0]),
                        np.where(x > y[-1], values[-1] + slope_high * (x - y[-1]), inside))

    return logit


def targeted_heavy(heights: np.ndarray, n_heavy: int, prediction, target: float,
                   rng: np.random.Generator) -> tuple[np.ndarray, float, float]:
    """Which of the particles at ``heights`` become heavy so that their r equals ``target``.

    The set is the Gumbel top-k draw from the predicted f(y + s) (see the module's
    docstring), s found by bisection; returns (is_heavy, r of the set, s).  A target beyond
    what any shift reaches raises :class:`TargetError`."""
    heights = np.asarray(heights, dtype=float)
    n = len(heights)
    if not 0 < n_heavy < n:
        raise TargetError(f"a targeted start needs both species, got {n_heavy} heavy of {n}")
    y_pred = prediction["y"].values
    logit = extended_logit(y_pred, prediction["heavy_fraction"].values)
    scaled = heights * (float(y_pred[-1]) / (2.0 * heights.mean()))
    gumbel = -np.log(-np.log(rng.random(n)))

    def drawn(shift):
        # log f = −log(1 + e^(−logit)), evaluated without overflow
        keys = -np.logaddexp(0.0, -logit(scaled + shift)) + gumbel
        is_heavy = np.zeros(n, dtype=bool)
        is_heavy[np.argpartition(-keys, n_heavy - 1)[:n_heavy]] = True
        return is_heavy, scaled_separation(heights, is_heavy)

    # f(y + s) falls with y: a larger s puts the heavy particles lower, r larger
    low, high = -SHIFT_RANGE * y_pred[-1], SHIFT_RANGE * y_pred[-1]
    r_low, r_high = drawn(low)[1], drawn(high)[1]
    if not r_low <= target <= r_high:
        # beyond the draw's reach (a dense, nearly fully segregated flow: the upper target
        # above what even the shifted profile gives): the extreme arrangement itself, the
        # heavy particles lowest (or highest), which lies beyond every steady state with a
        # mixed zone, so the start still lies on its side of the steady state
        order = np.argsort(heights)
        is_heavy = np.zeros(n, dtype=bool)
        is_heavy[order[:n_heavy] if target > r_high else order[-n_heavy:]] = True
        ratio = scaled_separation(heights, is_heavy)
        if (target > r_high and ratio < r_high) or (target < r_low and ratio > r_low):
            raise TargetError(f"target Δy/ȳ {target:.4f} is outside what the drawn profile "
                              f"reaches ({r_low:.4f} to {r_high:.4f}) and the sorted "
                              f"arrangement ({ratio:.4f}) is no further")
        LOG.warning("target Δy/ȳ %.4f is outside what the drawn profile reaches (%.4f to %.4f):"
                    " the extreme arrangement (heavy particles %s), Δy/ȳ %.4f", target, r_low,
                    r_high, "lowest" if target > r_high else "highest", ratio)
        return is_heavy, ratio, (high if target > r_high else low)
    for _ in range(BISECTION_STEPS):
        middle = 0.5 * (low + high)
        if drawn(middle)[1] < target:
            low = middle
        else:
            high = middle
    best = min((low, high), key=lambda s: abs(drawn(s)[1] - target))
    is_heavy, ratio = drawn(best)
    if not math.isfinite(ratio):
        raise TargetError("the drawn set has no scaled separation")
    return is_heavy, ratio, best
