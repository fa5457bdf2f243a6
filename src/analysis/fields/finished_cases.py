"""Finished DEM cases read for the analyses, and the settings every analysis shares.

Only cases whose fields say ``steady_state_status == "steady"`` enter a fit; the others
('jammed', 'accelerating', 'not_converged') are kept, flagged, for the report
(:func:`case_table`).

:class:`AnalysisSettings` holds the per-scene ``analysis:`` section of ``config.yaml`` (with
the defaults of the schema) and the configured predictor coefficients (``continuum:``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import xarray as xr

from analysis.core import paper
from analysis.fields.bracket_forecast import dataset_forecast
from analysis.fields.bulk_region import LAYERING_LIMIT, packing_fraction_variation
from analysis.fields.ordering import ORDERED
from analysis.fields.profiles import with_msd_strain_window
from analysis.fields.steady_errors import with_correlated_composition_errors
from analysis.fields.steady_state import STEADY


@dataclass(frozen=True)
class AnalysisSettings:
    """Settings of the fits, the comparison and the error-against-run-time analysis.

    bulk_exclusion : bins within this distance (d) of the base and of the free surface are
        left out of every fit (paper: ~3 d).
    surface_ratio : the free surface is where φ drops below this fraction of φ_bulk.
    error_floor : smallest per-point error in a fit, as a fraction of the median point error.
    heavy_fraction_limit : smallest number fraction of a species for its per-bin quantities
        to be used: D_H (D_L) enters the b fit where f (1 − f) exceeds it, and the
        segregation check (figs 13–14) uses bins with limit < f < 1 − limit (the paper notes
        deviations in the tails where f → 0).
    target_relative_error : relative standard error of b (and c) whose wall time is reported.
    drag_coefficient : c used when the scene has no tracer study (paper ≈ 3).
    diffusivity_slope : b used when the scene has no mixture study (paper 0.041).
    msd_strain_window : (min, max) strain γ̇τ of the MSD fit per bin, D refitted from the
        stored block MSD (:func:`analysis.fields.profiles.with_msd_strain_window`); None keeps the D
        the DEM job fitted over its time window [msd_fit_start, msd_max_lag].
    drag_fit_heights : the tracer heights y0 (d) whose cases enter the fit of c; the others
        are drawn in fig 4 only (the paper drops y = 6 and 18 from c); None: every height
        whose tracers' mean lies in the bulk.
    rheology_theta_max : the steepest base flow (degrees) the rheology fit takes
        (:mod:`analysis.fits.rheology`); steeper ones are compared with the fitted laws, not
        fitted (90: every flow).
    """

    bulk_exclusion: float = 3.0
    surface_ratio: float = 0.5
    error_floor: float = 0.2
    heavy_fraction_limit: float = 0.05
    target_relative_error: float = 0.02
    drag_coefficient: float = paper.DRAG_COEFFICIENT.value
    diffusivity_slope: float = paper.DIFFUSIVITY_SLOPE.value
    msd_strain_window: tuple[float, float] | None = None
    drag_fit_heights: tuple[float, ...] | None = None
    rheology_theta_max: float = 90.0

    @classmethod
    def from_scene(cls, scene: dict) -> "AnalysisSettings":
        analysis = dict(scene.get("analysis") or {})
        continuum = scene.get("continuum") or {}
        if "c" in continuum:
            analysis.setdefault("drag_coefficient", continuum["c"])
        if "b" in continuum:
            analysis.setdefault("diffusivity_slope", continuum["b"])
        known = set(cls.__dataclass_fields__)
        window = analysis.pop("msd_strain_window", None)
        heights = analysis.pop("drag_fit_heights", None)
        return cls(**{k: float(v) for k, v in analysis.items() if k in known},
                   msd_strain_window=None if window is None else tuple(float(v) for v in window),
                   drag_fit_heights=None if heights is None else tuple(float(v) for v in heights))

    def __post_init__(self):
        if self.msd_strain_window is not None:
            window = tuple(float(v) for v in self.msd_strain_window)
            if len(window) != 2 or not 0 <= window[0] < window[1]:
                raise ValueError(f"msd_strain_window must be [min, max] with 0 <= min < max, got "
                                 f"{list(self.msd_strain_window)}")
            object.__setattr__(self, "msd_strain_window", window)
        if self.drag_fit_heights is not None:
            heights = tuple(float(v) for v in self.drag_fit_heights)
            if not heights:
                raise ValueError("drag_fit_heights must list at least one tracer height (or be null)")
            object.__setattr__(self, "drag_fit_heights", heights)

    @classmethod
    def restricted(cls, values: dict) -> "AnalysisSettings":
        """Settings that hold only the keys of ``values`` (the other fields keep their
        defaults but cannot be read: reading one raises :class:`AttributeError`).

        Each analysis rule passes only the keys it reads (so that editing another key never
        reruns it); a key read but not passed would silently take its default, so its script
        builds its settings with this."""
        unknown = set(values) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"unknown analysis settings: {', '.join(sorted(unknown))}")
        settings = cls(**values)
        object.__setattr__(settings, "_readable", frozenset(values))
        return settings

    def __getattribute__(self, name):
        readable = object.__getattribute__(self, "__dict__").get("_readable")
        if readable is not None and name in AnalysisSettings.__dataclass_fields__ \
                and name not in readable:
            raise AttributeError(f"analysis setting {name!r} was not passed to this rule (it "
                                 f"has {', '.join(sorted(readable)) or 'none'}): add it to the "
                                 "keys the rule reads")
        return object.__getattribute__(self, name)

    def as_dict(self) -> dict:
        """The settings as a dict (of a restricted one: only its readable keys)."""
        readable = self.__dict__.get("_readable")
        if readable is None:
            return asdict(self)
        return {k: getattr(self, k) for k in self.__dataclass_fields__ if k in readable}

    def keys_for(self, keys) -> dict:
        """The subset ``keys`` of these settings (a rule's params)."""
        values = self.as_dict()
        return {k: values[k] for k in keys}


#: the settings :func:`open_fields` reads
OPEN_FIELDS_SETTINGS = ("msd_strain_window",)


def steady_state_status(ds: xr.Dataset) -> str:
    """The case's status for every analysis: its steady-state verdict, or ``ordered`` when
    its layer ordered into planes (:mod:`analysis.fields.ordering`): an ordered layer is not
    the paper's flow, so it is never certified and never pooled into a fit, whatever its
    steady-state verdict (kept in ``steady_state_status`` of its fields file)."""
    if ds.attrs.get("ordering_status") == ORDERED:
        return ORDERED
    return str(ds.attrs.get("steady_state_status", "unknown"))


def is_steady(ds: xr.Dataset) -> bool:
    return steady_state_status(ds) == STEADY


def open_fields(paths, settings: "AnalysisSettings") -> list[xr.Dataset]:
    """:func:`open_cases` of fields files, D refitted over the settings' strain window
    (``msd_strain_window``; unchanged without one), and a mixture's f(y) errors those of its
    production mean with the correlation of its equilibration segments
    (:func:`analysis.fields.steady_errors.with_correlated_composition_errors`)."""
    return [with_correlated_composition_errors(with_msd_strain_window(ds, settings.msd_strain_window))
            for ds in open_cases(paths)]


def open_cases(paths) -> list[xr.Dataset]:
    """Load fields (or tracers) files into memory, closing them; ``source_file`` attr = path."""
    datasets = []
    for path in paths:
        with xr.open_dataset(path) as ds:
            loaded = ds.load()
        loaded.attrs["source_file"] = str(Path(path))
        datasets.append(loaded)
    return datasets


def case_table(datasets) -> list[dict]:
    """One row per case: study, case, parameters, steady-state status, run cost, the
    layering diagnostic of the 1 d bins (``bulk_packing_variation``, ``layered``:
    :func:`analysis.fields.bulk_region.packing_fraction_variation` above ``LAYERING_LIMIT``)
    and the bin-independent ordering (``ordering_status``, its onset time and the largest
    layering amplitude, :mod:`analysis.fields.ordering`); for a bracketed mixture, how far
    its two starts ended from agreeing and the time they would need
    (``bracket_outlook``, ``bracket_forecast``: :mod:`analysis.fields.bracket_forecast`)."""
    rows = []
    for ds in datasets:
        a = ds.attrs
        rows.append({
            "study": str(a.get("study", "")), "case": str(a.get("case", "")),
            "theta_deg": float(a.get("theta_deg", float("nan"))),
            "friction": float(a.get("friction", float("nan"))),
            "mass_ratio": float(a.get("mass_ratio", float("nan"))),
            "heavy_fraction_total": float(a.get("heavy_fraction_total", float("nan"))),
            "steady_state_status": steady_state_status(ds),
            "used_in_fits": is_steady(ds),
            "simulated_time": float(a.get("simulated_time", float("nan"))),
            "production_time": float(a.get("production_time", float("nan"))),
            "wall_seconds": float(a.get("wall_seconds", float("nan"))),
            "bulk_packing_variation": (packing_fraction_variation(ds) if "packing_fraction" in ds
                                       else float("nan")),
        })
        variation = rows[-1]["bulk_packing_variation"]
        rows[-1]["layered"] = bool(variation == variation and variation > LAYERING_LIMIT)
        rows[-1]["ordering_status"] = str(a.get("ordering_status", "not_measured"))
        rows[-1]["ordering_onset_time"] = float(a.get("ordering_onset_time", float("nan")))
        rows[-1]["layering_amplitude_max"] = float(a.get("layering_amplitude_max", float("nan")))
        forecast = dataset_forecast(ds)
        rows[-1]["bracket_outlook"] = forecast.outlook if forecast else ""
        rows[-1]["bracket_forecast"] = forecast.summary() if forecast else ""
    return rows
