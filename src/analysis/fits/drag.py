"""Drag on a sinking heavy tracer: the Stokes-law coefficient c (§3.1, §4.1, figs 4–5).

A tracer of mass m_H sinking at velocity v in a flowing layer of light particles of viscosity
η feels the net gravity-minus-buoyancy force (m_H − 1) cosθ (3.26), balanced by the modified
Stokes drag cπηv (3.27):

    (m_H − 1) cos θ = c π η v                                                     (3.28)

Per tracer case (θ, m_H, y0) the sinking velocity of each tracer is v_i = −Δy_i / t_record
(``tracers.nc``), its mean height during the recording ȳ_i = (y_start + y_end)/2 (for the
bulk test), and η_i, φ_i are the profiles of the flow while the tracers were recorded
(:func:`recorded_flow`), averaged over the heights it crossed.  The point of the case is x = ⟨η v⟩, its
error the scatter of the run means (one run = one independent tracer selection) over
√(number of runs).

Per inclination, the points (x, (m_H − 1) cosθ) of all its tracer cases lie on a line through
the origin of slope cπ (fig 4).  The error is in x, so x = k (m_H − 1) cosθ is fitted
(:func:`analysis.fits.regression.fit_proportional`) and cπ = 1/k.  The error of c (and of the
c(φ) fit below) is the delete-one-run jackknife of the whole fit (:mod:`analysis.fits.resampling`;
with one run, the fit's own error σ_cπ = σ_k / k²).  The packing
fraction of the inclination is the mean of φ_i over the tracers of its used cases.  Then
c(φ) = c0 + c1 φ is a
weighted straight-line fit over inclinations (fig 5; the paper finds c ≈ 3 decreasing with φ).

The crossed-height average (:func:`crossed_mean`, from y_start to y_end) is the time average
of η or φ at the tracer while it sinks at a steady speed.

The viscosity while recorded (issue 21, point 4): a tracer case continues its base flow from
the base flow's steady restart for its runs (tens to hundreds of (d/g)^½), and a slow flow
wanders on that time scale: at 22° the bulk velocity of one tracer case goes from 1.2 to
1.9 (g d)^½ from run to run, and its mean shear rate lay 10–15 % below the base flow's
production.  η = τ_xy / γ̇ of the base flow's production is then not the η the tracers
sank through.  The shear stress is fixed by the momentum balance (τ_xy(y) = sinθ × the
weight above y, whatever the speed), so η while recorded is the base flow's τ_xy over the
shear rate of the tracer case's own fields (``fields.nc``, averaged over its runs):
η_rec(y) = τ_base(y) / γ̇_case(y) = η_base(y) γ̇_base(y) / γ̇_case(y), and φ is the case's own.
(Its own τ_xy would carry the heavy tracer's weight and its contacts in the bins it crosses.)
Without the case's fields (``flow`` None) the base flow's profiles are used, which assumes
a flow that stays as the base flow's production measured it; each point keeps the ratio
of the two crossed-mean η (``viscosity_recorded_over_base``).

Linearity (fig 4, issue 21): where an inclination has three or more tracer masses, the free
line ηv = k (m_H − 1) cosθ + a is fitted too; (3.28) holds when the intercept a lies within
2σ of zero (``linearity``: "linear" / "not linear"), with σ from the same jackknife.

Window check (§2: 2 (d/g)^½ discarded, 2 recorded): a tracer case of the same (θ, m_H, y0)
with a longer recording time (a sweep's ``record_time``, named ``_rec<time>``) is compared with
the case of the shortest one (``window_*`` variables: the two ηv and their difference in
units of its error); it is shown in fig 4 but is not part of the c fit.

Heights of the c fit: ``drag_fit_heights`` (analysis setting) lists the y0 whose cases enter
the fit of c; the others are drawn in fig 4 only (the paper drops y = 6 and 18 from c for
their different slopes).  Null: every height whose mean lies in the bulk.

Trend of c(φ) (fig 5): the slope with its jackknife error, its 2σ interval, its sign verdict,
and, from the measured scatter, the number of tracers per inclination at which the measured
slope would be 2σ from zero (errors scale as 1/√n).

Tracer cases are used when their base flow is steady and their mean height lies in the bulk
of the base flow (:mod:`analysis.fields.bulk_region`; the paper drops y = 6 and 18 at θ = 22–23°
for boundary effects), with the runs recorded before their own flow ordered
(:mod:`analysis.fits.tracer_flow`: the later runs are left out and η, φ while recorded come
from the earlier runs' blocks; ``flow_ordering_status``, ``runs_after_ordering``).  Every case left out keeps its reason (``reason``: the base flow's
status, the height, no tracer recorded, no viscosity) and its sinking velocity, and the note of
its inclination names it (:func:`left_out_text`), so a missing c says why it is missing
wherever it is shown (headline note, fig 4/5, log).

The jackknife replicates (one per left-out run) of c per inclination and of the c(φ) line
are kept (``c_replicate``, ``c_of_phi_*_replicate``): the predictor's band is recomputed from
them (:func:`analysis.comparison.steady.prediction_band`).

Reynolds number (§4.1): Re = ρ_m |v| / η with ρ_m = φ ρ_L, ρ_L = m_L / V = 6/π (table 1
units, d = 1); the paper's maximum is 0.185.  Which density: the paper writes Re = ρ_m v/η
without restating ρ_m; its only definition for a tracer in light particles is the effective
medium's ρ_m = φ ρ_L (§3.1, before eq. 3.1; eq. 3.8 with f = 0), so ρ_m is the bulk density of
the light medium at the tracer's height (φ of the base flow), not the tracer's density
m_H/V (which would make Re larger by m_H/φ), and the length is d = 1.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from analysis.continuum import ClippedLinearDrag
from analysis.core import paper
from analysis.core.contact import PARTICLE_VOLUME
from analysis.core.formatting import plus_minus
from analysis.core.variables import describe
from analysis.fields.bulk_region import bulk_limits
from analysis.fields.finished_cases import AnalysisSettings, is_steady
from analysis.fields.ordering import NOT_MEASURED
from analysis.fits.regression import LineFit, fit_line, fit_proportional, weighted_mean
from analysis.fits.resampling import jackknife_covariance, jackknife_stderr
from analysis.fits.tracer_flow import disordered_runs, state_note, state_reason

#: the analysis settings (:class:`analysis.fields.finished_cases.AnalysisSettings`) that
#: drag_fit_dataset reads, its callees' included: what its rule passes
ANALYSIS_SETTINGS = ("bulk_exclusion", "surface_ratio", "error_floor", "drag_fit_heights")

#: heights sampled (midpoint rule) between a tracer's start and end height for its
#: crossed-mean η and φ
CROSSED_SAMPLES = 21
#: σ within which the free fit's intercept must lie for the line to go through the origin
LINEARITY_SIGMAS = 2.0
#: fewest distinct tracer masses of an inclination for the linearity test
LINEARITY_MIN_MASSES = 3

LIGHT_DENSITY = 1.0 / PARTICLE_VOLUME  # ρ_L = m_L / V in m_L / d^3


def _profile(base: xr.Dataset, name: str, heights) -> np.ndarray:
    y, values = base["y"].values, base[name].values
    ok = np.isfinite(values)
    if ok.sum() < 2:
        return np.full(np.shape(heights), np.nan)
    return np.interp(heights, y[ok], values[ok], left=np.nan, right=np.nan)


def crossed_mean(base: xr.Dataset, name: str, start, end) -> np.ndarray:
    """The base flow's profile ``name`` averaged over the heights each tracer crossed, from
    ``start`` to ``end`` (the time average of its value at the tracer while it sinks at a
    steady speed), by the midpoint rule over :data:`CROSSED_SAMPLES` heights.

    >>> import numpy as np, xarray as xr
    >>> base = xr.Dataset({"packing_fraction": ("y", [0.50, 0.52, 0.54, 0.56])},
    ...                   coords={"y": [1.0, 2.0, 3.0, 4.0]})
    >>> crossed_mean(base, "packing_fraction", np.array([3.5, 2.0]), np.array([1.5, 2.0])).round(4)
    array([0.53, 0.52])
    """
    start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    weights = (np.arange(CROSSED_SAMPLES) + 0.5) / CROSSED_SAMPLES  # midpoint rule
    heights = start[:, None] + (end - start)[:, None] * weights[None, :]
    return np.nanmean(_profile(base, name, heights), axis=1) if start.size else np.zeros(0)


def recorded_flow(base: xr.Dataset, flow: xr.Dataset) -> xr.Dataset:
    """The profiles of the flow while a tracer case recorded: ``viscosity`` η_rec(y) =
    τ_base(y) / γ̇_flow(y) (the base flow's shear stress, fixed by the momentum balance, over
    the shear rate of the tracer case's own fields ``flow``) and ``packing_fraction`` of
    ``flow``, on the heights both share.  A bin where ``flow`` does not shear forward has no
    viscosity (NaN).

    >>> import xarray as xr
    >>> base = xr.Dataset({"viscosity": ("y", [20.0, 10.0]), "shear_rate": ("y", [0.2, 0.4]),
    ...                    "packing_fraction": ("y", [0.58, 0.56])}, coords={"y": [9.5, 10.5]})
    >>> flow = base.assign(shear_rate=("y", [0.16, 0.0]), packing_fraction=("y", [0.581, 0.561]))
    >>> rec = recorded_flow(base, flow)
    >>> [round(float(x), 3) for x in rec["viscosity"].values[:1]], bool(rec["viscosity"].isnull()[1])
    ([25.0], True)
    """
    y = np.intersect1d(base["y"].values, flow["y"].values)
    b, f = base.sel(y=y), flow.sel(y=y)
    rate = f["shear_rate"].values
    stress_over_rate = b["viscosity"].values * b["shear_rate"].values  # τ in η's sign convention
    with np.errstate(divide="ignore", invalid="ignore"):
        viscosity = np.where(rate > 0, stress_over_rate / rate, np.nan)
    return xr.Dataset({"viscosity": ("y", viscosity),
                       "packing_fraction": ("y", f["packing_fraction"].values)}, coords={"y": y})


def tracer_case_point(tracers: xr.Dataset, base: xr.Dataset, settings: AnalysisSettings,
                      recorded: xr.Dataset | None = None) -> dict:
    """One point of fig 4 for a tracer case: x = ⟨η v⟩ ± error, y = (m_H − 1) cos θ, with η
    and φ of the flow while recorded (``recorded``, the :func:`recorded_flow` of the tracer
    case's own fields; the base flow's profiles where it is None)."""
    theta = float(tracers.attrs["theta_deg"])
    mass_ratio = float(tracers.attrs["mass_ratio"])
    start, end = tracers["initial_height"].values, tracers["final_height"].values
    mean_height = 0.5 * (start + end)
    velocity = tracers["sinking_velocity"].values
    profiles = base if recorded is None else recorded
    eta = crossed_mean(profiles, "viscosity", start, end)
    phi = crossed_mean(profiles, "packing_fraction", start, end)
    eta_base = crossed_mean(base, "viscosity", start, end)
    eta_v = eta * velocity
    runs = tracers["block"].values
    run_ids = np.unique(runs)
    run_means = np.array([np.nanmean(eta_v[runs == r]) for r in run_ids])
    run_velocity = np.array([np.nanmean(velocity[runs == r]) for r in run_ids])
    n_runs = int(np.isfinite(run_means).sum())

    def stderr(values):
        values = values[np.isfinite(values)]
        return float(np.std(values, ddof=1) / math.sqrt(values.size)) if values.size >= 2 else math.nan

    lower, upper = bulk_limits(base, settings.bulk_exclusion, settings.surface_ratio)
    y_mean = float(np.nanmean(mean_height)) if mean_height.size else math.nan
    y0 = float(tracers.attrs.get("tracer_height", np.nan))
    fit_heights = settings.drag_fit_heights
    reasons = []
    if fit_heights is not None and not any(abs(y0 - h) < 1e-9 for h in fit_heights):
        reasons.append(f"y0 = {y0:g} d is not a height of the c fit (drag_fit_heights "
                       f"{', '.join(f'{h:g}' for h in fit_heights)}): figure 4 only")
    if not is_steady(base):
        reasons.append(f"base flow {base.attrs.get('steady_state_status')}")
    ordered = state_reason(tracers.attrs)
    if ordered:
        reasons.append(ordered)
    if not lower <= y_mean <= upper:
        reasons.append(f"mean height {y_mean:.2f} d outside the bulk [{lower:.2f}, {upper:.2f}] d")
    if velocity.size == 0 and not ordered:
        reasons.append("no tracer recorded")
    elif not np.isfinite(np.nanmean(run_means)):
        reasons.append("no viscosity at the tracer heights")
    eta_mean = float(np.nanmean(eta))
    phi_mean = float(np.nanmean(phi))
    v_mean = float(np.nanmean(run_velocity))
    return {
        "case": str(tracers.attrs.get("case")), "theta_deg": theta, "mass_ratio": mass_ratio,
        "tracer_height": y0, "record_time": float(tracers.attrs.get("record_time", np.nan)),
        "mean_height": y_mean, "n_tracers": int(velocity.size), "n_runs": n_runs,
        "net_force": (mass_ratio - 1.0) * math.cos(math.radians(theta)),
        "sinking_velocity": v_mean, "sinking_velocity_stderr": stderr(run_velocity),
        "viscosity": eta_mean, "packing_fraction": phi_mean,
        "viscosity_recorded_over_base": (eta_mean / float(np.nanmean(eta_base))
                                         if np.isfinite(eta_base).any() else math.nan),
        "viscosity_times_velocity": float(np.nanmean(run_means)),
        "viscosity_times_velocity_stderr": stderr(run_means),
        "reynolds_number": phi_mean * LIGHT_DENSITY * abs(v_mean) / eta_mean if eta_mean > 0 else math.nan,
        "flow_ordering_status": str(tracers.attrs.get("flow_ordering_status", NOT_MEASURED)),
        "runs_after_ordering": int(tracers.attrs.get("runs_after_ordering", 0)),
        "flow_velocity_drift": float(tracers.attrs.get("flow_velocity_drift", math.nan)),
        "state_note": state_note(tracers.attrs),
        "used": not reasons, "reason": "; ".join(reasons) if reasons else "used",
        # left out only because its height is drawn in fig 4 only
        "by_design": len(reasons) == 1 and reasons[0].endswith("figure 4 only"),
    }


def left_out_text(points: list[dict]) -> str:
    """The left-out tracer cases of ``points``, each with its reason and how fast its
    tracers sank: 'case (base flow not_converged; sank at 0.109 ± 0.025, 48 tracers)'."""
    return "; ".join(
        f"{p['case']} ({p['reason']}; sank at {plus_minus(p['sinking_velocity'], p['sinking_velocity_stderr'], 3)}"
        f" d/(d/g)^0.5, {p['n_tracers']} tracers)" for p in points
        if not p["used"] and not p.get("by_design"))


def design_text(points: list[dict]) -> str:
    """The cases kept out of the c fit by the scene's design (a height drawn in fig 4 only,
    a window check), by name: 'fig 4 only: a, b; window check: c'."""
    figure = [p["case"] for p in points if p.get("by_design") and not p.get("window_reference")]
    window = [p["case"] for p in points if p.get("by_design") and p.get("window_reference")]
    return "; ".join(x for x in (f"fig 4 only: {', '.join(figure)}" if figure else "",
                                 f"window check: {', '.join(window)}" if window else "") if x)


def _inclination_note(points: list[dict], c_pi: float) -> str:
    """Why c of an inclination is missing, and which of its tracer cases were left out."""
    used = [p for p in points if p["used"]]
    left = left_out_text(points)
    partial = "; ".join(p["state_note"] for p in used if p.get("state_note"))
    if math.isfinite(c_pi):
        return "; ".join(x for x in (f"left out: {left}" if left else "", partial) if x)
    if not used:
        return f"no usable tracer case: {left}" if left else "no tracer case"
    velocities = ", ".join(f"{p['case']} v = {plus_minus(p['sinking_velocity'], p['sinking_velocity_stderr'], 3)}"
                           for p in used)
    return (f"no positive slope: the {len(used)} used tracer case(s) did not sink on average ({velocities})"
            + (f"; left out: {left}" if left else ""))


def fit_inclination(points: list[dict], settings: AnalysisSettings) -> dict:
    """cπ and c of one inclination from its used tracer points (fit x = k (m_H − 1) cosθ).

    Examples
    --------
    Tracers of m_H = 2-20 that obey the granular Stokes law (3.28), (m_H − 1) cosθ =
    c π η v, with c = 2.5 exactly give c back:

    >>> import math
    >>> from analysis.fields.finished_cases import AnalysisSettings
    >>> def point(m_H, c=2.5, theta=25.0):
    ...     force = (m_H - 1) * math.cos(math.radians(theta))
    ...     return {"used": True, "theta_deg": theta, "net_force": force, "mass_ratio": m_H,
    ...             "viscosity_times_velocity": force / (c * math.pi), "n_tracers": 16,
    ...             "viscosity_times_velocity_stderr": 0.01, "packing_fraction": 0.56}
    >>> fit = fit_inclination([point(m) for m in (2.0, 5.0, 10.0, 20.0)], AnalysisSettings())
    >>> round(fit["c"], 6), fit["n_cases"], fit["packing_fraction"]
    (2.5, 4, 0.56)

    With four masses the free line ηv = k (m_H − 1) cosθ + a is fitted as well; its
    intercept is zero here, so the law is linear through the origin:

    >>> abs(fit["free_fit_intercept"]) < 1e-9, fit["n_masses"]
    (True, 4)
    """
    used = [p for p in points if p["used"]]
    theta = points[0]["theta_deg"]
    net = np.array([p["net_force"] for p in used])
    x = np.array([p["viscosity_times_velocity"] for p in used])
    x_err = np.array([p["viscosity_times_velocity_stderr"] for p in used])
    fit = fit_proportional(net, x, x_err, error_floor=settings.error_floor)
    k, k_err = fit.slope, fit.slope_stderr
    if math.isfinite(k) and k > 0:
        c_pi, c_pi_err = 1.0 / k, k_err / k**2
    else:
        c_pi, c_pi_err = math.nan, math.nan
    # φ of the inclination: the mean over the tracers of its used cases
    n_tracers = np.array([p["n_tracers"] for p in used], dtype=float)
    phis = np.array([p["packing_fraction"] for p in used])
    phi = (float(np.sum(n_tracers * phis) / np.sum(n_tracers)) if phis.size and n_tracers.sum() > 0
           else math.nan)
    n_masses = len({p["mass_ratio"] for p in used})
    intercept = intercept_err = math.nan
    if n_masses >= LINEARITY_MIN_MASSES:
        free = fit_line(net, x, x_err, error_floor=settings.error_floor)
        intercept, intercept_err = free.intercept, free.intercept_stderr
    return {
        "theta_deg": theta, "n_cases": len(used), "n_tracers": int(n_tracers.sum()),
        "n_masses": n_masses,
        "c_pi": c_pi, "c_pi_stderr": c_pi_err,
        "c": c_pi / math.pi, "c_stderr": c_pi_err / math.pi,
        "packing_fraction": phi,
        "packing_fraction_spread": float(np.std(phis, ddof=1)) if phis.size > 1 else math.nan,
        "mobility_slope": k, "mobility_slope_stderr": k_err, "chi2_reduced": fit.chi2_reduced,
        "free_fit_intercept": intercept, "free_fit_intercept_stderr": intercept_err,
        "note": _inclination_note(points, c_pi), "design_note": design_text(points),
    }


def linearity_verdict(intercept: float, intercept_err: float) -> str:
    """'linear' when the free fit's intercept lies within :data:`LINEARITY_SIGMAS` σ of zero
    (eq. 3.28 goes through the origin), 'not linear' beyond, '' without a test."""
    if not (math.isfinite(intercept) and math.isfinite(intercept_err) and intercept_err > 0):
        return ""
    return "linear" if abs(intercept) <= LINEARITY_SIGMAS * intercept_err else "not linear"


def mark_window_checks(points: list[dict]) -> None:
    """Among the tracer cases of one (θ, m_H, y0), the one of the shortest recording time is
    the measurement; each longer one is a window check of it (``window_reference`` names it)
    and leaves the c fit.  In place."""
    groups: dict = {}
    for p in points:
        p.setdefault("window_reference", "")
        groups.setdefault((p["theta_deg"], p["mass_ratio"], p["tracer_height"]), []).append(p)
    for group in groups.values():
        group = sorted(group, key=lambda p: p["record_time"])
        for p in group[1:]:
            if p["record_time"] > group[0]["record_time"]:
                p["window_reference"] = group[0]["case"]
                why = (f"window check: recorded {p['record_time']:.3g} (d/g)^0.5 against "
                       f"{group[0]['record_time']:.3g} of {group[0]['case']}")
                p["by_design"] = p["used"] or p.get("by_design", False)
                p["reason"] = why if p["used"] else f"{why}; {p['reason']}"
                p["used"] = False


def window_checks(points: list[dict]) -> list[dict]:
    """ηv of each window-check case against the case it checks: the difference and its error
    (the two cases' run scatters combined as independent: their first runs share the same
    tracers, which makes this error an upper bound), and whether ηv changed beyond 2σ."""
    by_case = {p["case"]: p for p in points}
    rows = []
    for p in points:
        ref = by_case.get(p.get("window_reference") or "")
        if ref is None:
            continue
        diff = p["viscosity_times_velocity"] - ref["viscosity_times_velocity"]
        err = math.hypot(p["viscosity_times_velocity_stderr"], ref["viscosity_times_velocity_stderr"])
        rows.append({
            "case": p["case"], "reference_case": ref["case"], "theta_deg": p["theta_deg"],
            "record_time": p["record_time"], "reference_record_time": ref["record_time"],
            "eta_v": p["viscosity_times_velocity"], "eta_v_stderr": p["viscosity_times_velocity_stderr"],
            "reference_eta_v": ref["viscosity_times_velocity"],
            "reference_eta_v_stderr": ref["viscosity_times_velocity_stderr"],
            "difference": diff, "difference_stderr": err,
            "verdict": ("" if not (math.isfinite(diff) and math.isfinite(err) and err > 0) else
                        "unchanged" if abs(diff) <= 2.0 * err else "changed"),
        })
    return rows


def trend_resolution(slope: float, slope_err: float, tracers_per_inclination: float) -> dict:
    """The 2σ interval of dc/dφ, the smallest slope resolvable at 2σ with the tracers used
    (2σ), and the tracers per inclination at which the measured slope would lie 2σ from zero,
    from the measured scatter (errors scale as 1/√n).

    >>> r = trend_resolution(-10.0, 10.0, 100)
    >>> r["interval_2sigma"], r["resolvable_slope"], r["tracers_needed"]
    ((-30.0, 10.0), 20.0, 400)
    """
    if not (math.isfinite(slope) and math.isfinite(slope_err) and slope_err > 0):
        return {"interval_2sigma": (math.nan, math.nan), "resolvable_slope": math.nan,
                "tracers_needed": None}
    needed = (int(math.ceil(tracers_per_inclination * (2.0 * slope_err / slope) ** 2))
              if slope != 0 and math.isfinite(tracers_per_inclination) else None)
    return {"interval_2sigma": (slope - 2.0 * slope_err, slope + 2.0 * slope_err),
            "resolvable_slope": 2.0 * slope_err, "tracers_needed": needed}


def fit_drag_coefficient_of_packing(inclinations: list[dict], settings: AnalysisSettings) -> LineFit:
    """c(φ) = intercept + slope · φ over the inclinations with a finite c (fig 5)."""
    ok = [r for r in inclinations if math.isfinite(r["c"]) and math.isfinite(r["packing_fraction"])]
    return fit_line([r["packing_fraction"] for r in ok], [r["c"] for r in ok],
                    [r["c_stderr"] for r in ok], error_floor=settings.error_floor)


def _fit_inclinations(tracer_cases, settings: AnalysisSettings):
    """Points of every tracer case and the fit of each inclination, from ``(tracers,
    base_fields, recorded profiles or None)`` triples."""
    points = [tracer_case_point(t, b, settings, recorded) for t, b, recorded in tracer_cases]
    mark_window_checks(points)
    by_theta = {}
    for p in points:
        by_theta.setdefault(p["theta_deg"], []).append(p)
    return points, [fit_inclination(by_theta[t], settings) for t in sorted(by_theta)]


def drag_fit_dataset(tracer_cases, settings: AnalysisSettings) -> xr.Dataset:
    """Fit of c per inclination and of c(φ) from ``(tracers, base_fields, case_fields)``
    triples (the tracer case's own fields give η and φ while recorded, :func:`recorded_flow`;
    a ``(tracers, base_fields)`` pair uses the base flow's).

    Returns the Dataset of ``fits/drag.nc``: per tracer case (dim ``tracer_case``), per
    inclination (dim ``inclination``), c(φ) fit in the attributes.
    """
    # the runs before the case's own flow ordered (tracer_flow), and the profiles while
    # recorded once per case, not once per jackknife replicate
    guarded = []
    for case in tracer_cases:
        tracers, flow = disordered_runs(case[0], case[2] if len(case) > 2 else None)
        guarded.append((tracers, case[1], None if flow is None else recorded_flow(case[1], flow)))
    tracer_cases = guarded
    points, inclinations = _fit_inclinations(tracer_cases, settings)
    line = fit_drag_coefficient_of_packing(inclinations, settings)
    line_errors = {"intercept_stderr": line.intercept_stderr, "slope_stderr": line.slope_stderr,
                   "covariance": line.covariance}
    run_sets = [set(np.unique(case[0]["block"].values).tolist()) for case in tracer_cases]
    # every run of every case is deleted once (runs of one index across cases are independent,
    # so grouping them by index is a valid delete-one-group jackknife; the intersection would
    # leave the runs beyond the shortest case's never deleted)
    runs = sorted(set.union(*run_sets)) if run_sets else []
    method = "weighted fit, Birge-inflated (fewer than two runs)"
    c_replicates = np.zeros((0, len(inclinations)))
    line_replicates = np.zeros((0, 2))
    if len(runs) >= 2:
        # delete-one-run jackknife of the whole fit (point errors recomputed in each replicate)
        replicates = []
        for run in runs:
            subset = [(case[0].isel(tracer=np.flatnonzero(case[0]["block"].values != run)), *case[1:])
                      for case in tracer_cases]
            replicates.append(_fit_inclinations(subset, settings)[1])
        for i, row in enumerate(inclinations):
            err = jackknife_stderr([rep[i]["c"] for rep in replicates])
            row["c_stderr_fit"], row["c_stderr"] = row["c_stderr"], err
            row["c_pi_stderr"] = math.pi * err
            if math.isfinite(row["free_fit_intercept"]):
                row["free_fit_intercept_stderr"] = jackknife_stderr(
                    [rep[i]["free_fit_intercept"] for rep in replicates])
            missing = sum(not math.isfinite(rep[i]["c"]) for rep in replicates)
            if math.isfinite(row["c"]) and missing:
                row["note"] = "; ".join(x for x in (
                    f"no error estimate: {missing} of {len(replicates)} delete-one-run replicates "
                    "gave no c (the tracers of the remaining runs did not sink on average)", row["note"]) if x)
        line = fit_drag_coefficient_of_packing(inclinations, settings)
        fixed = [row["c_stderr"] for row in inclinations]
        lines = [fit_drag_coefficient_of_packing(
            [{**rep[i], "c_stderr": fixed[i]} for i in range(len(rep))], settings) for rep in replicates]
        line_errors = {
            "intercept_stderr": jackknife_stderr([ln.intercept for ln in lines]),
            "slope_stderr": jackknife_stderr([ln.slope for ln in lines]),
            "covariance": jackknife_covariance([ln.intercept for ln in lines], [ln.slope for ln in lines]),
        }
        method = f"delete-one-run jackknife over {len(runs)} runs"
        c_replicates = np.array([[r["c"] for r in rep] for rep in replicates], dtype=float)
        line_replicates = np.array([[ln.intercept, ln.slope] for ln in lines], dtype=float)
    # units and long names: analysis.core.variables; what the per-case columns are taken from:
    case_columns = {
        "theta_deg": None, "mass_ratio": None, "tracer_height": None, "mean_height": None,
        "n_tracers": None, "n_runs": None, "net_force": None,
        "sinking_velocity": "mean over the tracers of the case",
        "sinking_velocity_stderr": "scatter of the runs",
        "viscosity": "viscosity while recorded at the tracer heights (base-flow shear stress over the case's shear rate)",
        "viscosity_recorded_over_base": "crossed-mean viscosity while recorded over the base flow's",
        "packing_fraction": "packing fraction while recorded at the tracer heights",
        "viscosity_times_velocity": "mean eta v (x axis of fig 4)",
        "viscosity_times_velocity_stderr": "scatter of the runs",
        "reynolds_number": None, "record_time": None,
        "runs_after_ordering": "runs recorded after the case's own flow ordered (left out)",
        "flow_velocity_drift": "largest relative departure of v_x at y0 over tenths of the runs kept from the first tenth",
    }
    ds = xr.Dataset(coords={"tracer_case": ("tracer_case", [p["case"] for p in points])})
    for key, comment in case_columns.items():
        ds[key] = ("tracer_case", np.array([p[key] for p in points], dtype=float),
                   {"comment": comment} if comment else {})
    ds["used"] = ("tracer_case", np.array([int(p["used"]) for p in points]))
    ds["flow_ordering_status"] = ("tracer_case", np.array([p["flow_ordering_status"] for p in points], dtype=str))
    ds["reason"] = ("tracer_case", np.array([p["reason"] for p in points], dtype=str))
    ds["window_reference"] = ("tracer_case", np.array([p["window_reference"] for p in points], dtype=str))
    inclination_columns = ("c_pi", "c_pi_stderr", "c", "c_stderr", "packing_fraction",
                           "packing_fraction_spread", "n_cases", "n_tracers", "n_masses",
                           "chi2_reduced", "free_fit_intercept", "free_fit_intercept_stderr")
    ds = ds.assign_coords(inclination=("inclination", np.array([r["theta_deg"] for r in inclinations], dtype=float)))
    for key in inclination_columns:
        ds[key + ("_of_inclination" if key in ds else "")] = (
            "inclination", np.array([r[key] for r in inclinations], dtype=float))
    ds["note"] = ("inclination", np.array([r["note"] for r in inclinations], dtype=str))
    ds["design_note"] = ("inclination", np.array([r["design_note"] for r in inclinations], dtype=str))
    ds["linearity"] = ("inclination", np.array(
        [linearity_verdict(r["free_fit_intercept"], r["free_fit_intercept_stderr"]) for r in inclinations], dtype=str))
    checks = window_checks(points)
    ds = ds.assign_coords(window_check=("window_check", np.array([w["case"] for w in checks], dtype=str)))
    for key in ("reference_case", "verdict"):
        ds[f"window_{key}"] = ("window_check", np.array([w[key] for w in checks], dtype=str))
    for key in ("theta_deg", "record_time", "reference_record_time", "eta_v", "eta_v_stderr",
                "reference_eta_v", "reference_eta_v_stderr", "difference", "difference_stderr"):
        ds[f"window_{key}"] = ("window_check", np.array([w[key] for w in checks], dtype=float))
    fitted = [r for r in inclinations if math.isfinite(r["c"])]
    tracers_per_inclination = (float(np.mean([r["n_tracers"] for r in fitted])) if fitted else math.nan)
    resolution = trend_resolution(line.slope, line_errors["slope_stderr"], tracers_per_inclination)
    ds["c_replicate"] = (("replicate", "inclination"), c_replicates)
    ds["c_of_phi_intercept_replicate"] = ("replicate", line_replicates[:, 0])
    ds["c_of_phi_slope_replicate"] = ("replicate", line_replicates[:, 1])
    used_re = ds["reynolds_number"].where(ds["used"] == 1)
    max_re = float(used_re.max()) if np.isfinite(used_re).any() else math.nan
    ds.attrs.update({
        "title": "Drag on heavy tracers: (m_H - 1) cos(theta) = c pi eta v (eq. 3.28, figs 4-5)",
        "c_of_phi_intercept": line.intercept, "c_of_phi_slope": line.slope,
        "c_of_phi_intercept_stderr": line_errors["intercept_stderr"],
        "c_of_phi_slope_stderr": line_errors["slope_stderr"],
        "c_of_phi_covariance": line_errors["covariance"], "c_error_method": method,
        "c_of_phi_chi2_reduced": line.chi2_reduced, "c_of_phi_n_points": line.n_points,
        "c_of_phi_slope_interval_2sigma": list(resolution["interval_2sigma"]),
        "c_of_phi_resolvable_slope": resolution["resolvable_slope"],
        "c_of_phi_tracers_per_inclination": tracers_per_inclination,
        "c_of_phi_tracers_needed": (-1 if resolution["tracers_needed"] is None
                                    else resolution["tracers_needed"]),
        "max_reynolds_number": max_re, "paper_max_reynolds_number": paper.MAX_REYNOLDS_NUMBER.value,
        "light_density": LIGHT_DENSITY, "bulk_exclusion": settings.bulk_exclusion,
    })
    return describe(ds)


class DragCoefficientModel:
    """c as used downstream (T_E = cπηD, the predictor): c(φ) from the fit when two or more
    inclinations were fitted, clipped to the fitted φ range (no extrapolation); the single
    fitted c with one inclination; else the configured c.  ``description`` says which."""

    def __init__(self, coefficients: dict):
        fit = coefficients.get("c_of_phi") or {}
        points = [p for p in coefficients.get("c") or [] if p.get("c") is not None]
        self.constant = float(coefficients.get("c_configured", paper.DRAG_COEFFICIENT.value))
        self.intercept = fit.get("intercept")
        self.slope = fit.get("slope")
        phis = [p["packing_fraction"] for p in points]
        positive = (self.intercept is not None and self.slope is not None and len(points) >= 2
                    and min(self.intercept + self.slope * min(phis),
                            self.intercept + self.slope * max(phis)) > 0)
        if positive:
            self.phi_range = (min(phis), max(phis))
            self.kind = "fitted c(phi)"
            self.description = (f"c(phi) = {self.intercept:.4g} + ({self.slope:.4g}) phi fitted to "
                                f"{len(points)} inclinations, phi clipped to [{self.phi_range[0]:.3f}, "
                                f"{self.phi_range[1]:.3f}]")
        elif points:
            values = np.array([p["c"] for p in points])
            errors = np.array([p.get("c_stderr") or np.nan for p in points], dtype=float)
            self.constant = float(weighted_mean(values, errors)[0])
            self.intercept = self.slope = None
            self.kind = "fitted c (constant)"
            where = ", ".join(f"{p['theta_deg']:g}" for p in points)
            why = ("one inclination: no c(phi) trend" if len(points) == 1 else
                   "the linear c(phi) turns non-positive in the fitted range")
            self.description = (f"c = {self.constant:.4g}, weighted mean of the c fitted at theta = "
                                f"{where} deg ({why})")
        else:
            self.intercept = self.slope = None
            self.kind = "configured c"
            self.description = (f"configured c = {self.constant:g} ("
                                + coefficients.get("c_source", "no tracer fit") + ")")

    def law(self) -> ClippedLinearDrag | None:
        """The fitted c(φ) as plain numbers (None when c is a constant)."""
        if self.intercept is None:
            return None
        return ClippedLinearDrag(float(self.intercept), float(self.slope), *map(float, self.phi_range))

    def __call__(self, phi):
        if self.intercept is None:
            return np.full(np.shape(phi), self.constant) if np.ndim(phi) else self.constant
        return self.law()(phi)


def drag_model_replicates(coefficients: dict) -> list[DragCoefficientModel]:
    """The c model of each delete-one-run jackknife replicate of the tracer fit: the c of
    every inclination and the c(φ) line refitted with run j left out (``c_replicates``,
    ``c_of_phi.*_replicates`` of coefficients.json), in the same
    :class:`DragCoefficientModel` rules.  Empty when c is the configured value, or when the
    replicates are missing or incomplete (then the predictor's band has no c part)."""
    if DragCoefficientModel(coefficients).kind == "configured c":
        return []
    rows = [p for p in coefficients.get("c") or [] if p.get("c") is not None]
    lengths = {len(p.get("c_replicates") or []) for p in rows}
    fit = coefficients.get("c_of_phi")
    if fit:
        lengths |= {len(fit.get("intercept_replicates") or []), len(fit.get("slope_replicates") or [])}
    n = min(lengths) if lengths else 0
    if n < 2 or len(lengths) != 1:
        return []
    values = [p["c_replicates"] for p in rows] + ([fit["intercept_replicates"], fit["slope_replicates"]] if fit else [])
    if any(v is None for column in values for v in column):
        return []
    models = []
    for j in range(n):
        doc = dict(coefficients)
        doc["c"] = [{**p, "c": p["c_replicates"][j]} if p.get("c") is not None else p
                    for p in coefficients["c"]]
        if fit:
            doc["c_of_phi"] = {**fit, "intercept": fit["intercept_replicates"][j],
                               "slope": fit["slope_replicates"][j]}
        models.append(DragCoefficientModel(doc))
    return models
