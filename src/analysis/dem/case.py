"""The definition of one chute-flow case: what is simulated and by which protocol (§2).

:class:`ChuteCase` (geometry, species, contact model, start, seed), :class:`Protocol` (run
lengths, steady-state test, averaging) and :class:`TracerSetup` (the tracer study of §4.1)
are plain data; the functions below turn them into numbers of particles, bins and steps
exactly as the driver (:mod:`.chute`) runs them, so that the cost estimate
(:mod:`analysis.campaign.cost_estimate`) can count steps without LAMMPS.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from dataclasses import fields as dataclass_fields

import numpy as np

from analysis.core.contact import PARTICLE_VOLUME, ContactModel

#: initial arrangements of a mixture (:class:`ChuteCase`)
FLOWING_ARRANGEMENTS = ("predicted_flowing", "predicted_below", "predicted_above",
                        "heavy_on_bottom_flowing", "targeted_over", "targeted_under")
ARRANGEMENTS = ("heavy_on_top", "heavy_on_bottom", "mixed", "predicted", *FLOWING_ARRANGEMENTS)
#: the bins of the profiles reach this multiple of the nominal layer height: above the
#: free surface of a layer dilated by the flow (φ drops from ~0.58 nominal to ~0.5)
PROFILE_TOP_OVER_HEIGHT = 1.6
#: fewest bins of a profile (a layer thinner than three bins has no bulk)
MIN_PROFILE_BINS = 3


@dataclass
class Protocol:
    """Run-length and averaging settings (times in (d/g)^½)."""

    spinup_theta_deg: float = 30.0
    spinup_time: float = 20.0
    segment_time: float = 5.0
    steady_window: int = 6
    min_equilibration_time: float = 30.0
    max_equilibration_time: float = 300.0
    energy_tolerance: float = 0.03
    profile_tolerance: float = 0.03
    separation_tolerance: float = 0.02
    jam_energy: float = 1.0e-3
    production_time: float = 100.0
    n_blocks: int = 5
    sample_interval: float = 0.1
    average_every_steps: int = 50
    msd_max_lag: float = 3.0
    msd_fit_start: float = 0.5
    msd_origin_interval: float = 1.0
    nominal_packing_fraction: float = 0.58
    #: convergence-aware stopping: after ``n_blocks`` blocks, production goes on block by
    #: block until the relative standard error of the bulk mean velocity (and, in
    #: mixtures, the RMS standard error of f over the bulk bins) is below ``target_error``,
    #: or ``max_blocks`` blocks have run.  None: exactly ``n_blocks`` blocks.
    target_error: float | None = None
    max_blocks: int | None = None


@dataclass
class TracerSetup:
    """Tracer study (§2, §4.1): per block, ``per_run`` tracers at height y0 get mass m_H."""

    height: float = 10.0
    #: None until set: the campaign sets the paper's dilution for the box (16 per 400 d²,
    #: :func:`analysis.campaign.config.tracers_per_run`) unless the scene gives a number
    per_run: int | None = None
    discard_time: float = 2.0
    record_time: float = 2.0
    separation_time: float = 2.0
    min_separation: float = 3.0
    sample_steps: int = 20


@dataclass
class ChuteCase:
    """One case: a layer of nominal height H (d) on the rough base of an L_x × L_z box at
    inclination θ; a mixture has a number fraction f_T of heavy particles of mass m_H."""

    name: str
    study: str
    theta_deg: float
    height: float
    length_x: float
    length_z: float
    mass_ratio: float = 1.0
    heavy_fraction: float = 0.0
    seed: int = 1
    bin_width: float = 1.0
    contact: ContactModel = field(default_factory=ContactModel)
    protocol: Protocol = field(default_factory=Protocol)
    tracer: TracerSetup | None = None
    #: mixtures (see :data:`ARRANGEMENTS`): "heavy_on_top" (the paper's start, §2),
    #: "heavy_on_bottom", "mixed" (heavy sites at random), "predicted" (warm start: heavy
    #: lattice sites drawn from the continuum model's f(y)), or a flowing warm start: the
    #: layer spins up light only and heavy masses are then drawn by height from the
    #: prediction ("predicted_flowing"), from it shifted down by ``warm_start_shift``
    #: (heavier below than predicted: "predicted_below") or up ("predicted_above"), or
    #: given to the lowest flowing particles ("heavy_on_bottom_flowing": complete
    #: segregation, Δy at its largest, so certainly on the over-segregated side)
    initial_arrangement: str = "heavy_on_top"
    #: continuum coefficients of the warm start's predicted f(y) (``predicted`` only):
    #: D = b γ̇ (eq. 3.31) and the Stokes drag coefficient c (eq. 3.28)
    warm_start_b: float | None = None
    warm_start_c: float | None = None
    #: d by which "predicted_below" / "predicted_above" shift the predicted f(y) down / up
    warm_start_shift: float = 0.0
    #: the fitted rheology file (``rheology.json``) of the warm start's prediction (None:
    #: table 2); and, for "targeted_over" / "targeted_under" (:mod:`analysis.dem.targeted`),
    #: the scaled separation Δy/ȳ the heavy assignment hits
    warm_start_rheology: str | None = None
    #: the fitted c(φ) law the targeted starts' prediction uses
    #: (:class:`analysis.continuum.ClippedLinearDrag` numbers; None: ``warm_start_c``)
    warm_start_c_of_phi: dict | None = None
    target_ratio: float | None = None

    def __post_init__(self):
        if self.initial_arrangement not in ARRANGEMENTS:
            raise ValueError(f"case {self.name}: initial_arrangement must be one of "
                             f"{', '.join(ARRANGEMENTS)}, got {self.initial_arrangement!r}")
        if self.warm_started and (self.warm_start_b is None or self.warm_start_c is None):
            raise ValueError(f"case {self.name}: the predicted warm start needs the continuum "
                             f"coefficients b and c (warm_start_b, warm_start_c)")

    @property
    def warm_started(self) -> bool:
        return self.study == "mixture" and self.initial_arrangement.startswith(
            ("predicted", "targeted"))

    @property
    def flowing_start(self) -> bool:
        """Heavy masses are assigned after a light-only spin-up (a flowing warm start)."""
        return self.study == "mixture" and self.initial_arrangement in FLOWING_ARRANGEMENTS

    @property
    def profile_shift(self) -> float:
        """d by which the drawn heavy profile lies below (> 0) the predicted one."""
        return {"predicted_below": 1.0, "predicted_above": -1.0}.get(
            self.initial_arrangement, 0.0) * self.warm_start_shift

    @property
    def masses(self):
        if self.study == "mixture" and self.heavy_fraction > 0:
            return (1.0, self.mass_ratio)
        return (1.0,)

    @property
    def timestep(self) -> float:
        return self.contact.timestep(self.masses)

    def attributes(self) -> dict:
        attrs = {
            "case": self.name, "study": self.study, "theta_deg": self.theta_deg,
            "mass_ratio": self.mass_ratio, "heavy_fraction_total": self.heavy_fraction,
            "layer_height_nominal": self.height, "length_x": self.length_x,
            "length_z": self.length_z, "seed": self.seed, "bin_width": self.bin_width,
            "normal_stiffness": self.contact.normal_stiffness,
            "tangential_stiffness": self.contact.tangential_stiffness,
            "restitution_normal": self.contact.restitution, "restitution_tangential": 1.0,
            "friction": self.contact.friction,
            "collision_time_lightest_pair": self.contact.lightest_pair_collision_time(self.masses),
            "timestep": self.timestep, "timestep_over_collision_time": self.contact.timestep_fraction,
            "initial_arrangement": self.initial_arrangement if self.study == "mixture" else "",
        }
        if self.warm_started:
            attrs.update(warm_start_b=self.warm_start_b, warm_start_c=self.warm_start_c)
        if self.profile_shift:
            attrs.update(warm_start_shift=self.profile_shift)
        if self.warm_start_rheology:
            attrs.update(warm_start_rheology=self.warm_start_rheology)
        if self.warm_start_c_of_phi:
            attrs.update({f"warm_start_c_of_phi_{k}": float(v)
                          for k, v in self.warm_start_c_of_phi.items()})
        if self.target_ratio is not None:
            attrs.update(target_ratio_start=self.target_ratio)
        attrs.update({f"protocol_{k}": v for k, v in asdict(self.protocol).items()})
        if self.tracer is not None:
            attrs.update({f"tracer_{k}": v for k, v in asdict(self.tracer).items()})
        return attrs


def start_shift(bracket: dict, arrangement: str) -> float:
    """d by which the start ``arrangement`` shifts the predicted f(y): ``shift``, or
    ``shift_above`` for predicted_above where it is set."""
    if arrangement == "predicted_above" and bracket.get("shift_above") is not None:
        return float(bracket["shift_above"])
    return float(bracket["shift"])


def flowing_particle_count(case: ChuteCase) -> int:
    """N = φ_nominal L_x L_z H / V_p flowing particles of a new layer."""
    return int(round(case.protocol.nominal_packing_fraction * case.length_x * case.length_z
                     * case.height / PARTICLE_VOLUME))


def segment_steps(protocol: Protocol, timestep: float) -> tuple[int, int]:
    """Steps of one equilibration segment (a multiple of the sampling interval) and the
    sampling interval of its averages, in steps."""
    seg_steps = max(1, int(round(protocol.segment_time / timestep)))
    every = max(1, min(protocol.average_every_steps, seg_steps))
    return every * max(1, seg_steps // every), every


def equilibration_segments(protocol: Protocol) -> tuple[int, int]:
    """Segments before the first steady-state test and the most segments run."""
    max_segments = max(protocol.steady_window,
                       int(math.ceil(protocol.max_equilibration_time / protocol.segment_time)))
    return int(math.ceil(protocol.min_equilibration_time / protocol.segment_time)), max_segments


def production_plan(case: ChuteCase, timestep: float) -> dict:
    """Steps per sample and per block, number of blocks, MSD lags (deterministic)."""
    p, tracer = case.protocol, case.tracer
    every = max(1, p.average_every_steps)
    sample_steps = every * max(1, int(round(p.sample_interval / timestep / every)))
    if tracer is not None:
        block_time = tracer.separation_time + tracer.discard_time + tracer.record_time
    else:
        block_time = p.production_time / p.n_blocks
    samples_per_block = max(1, int(round(block_time / (sample_steps * timestep))))
    sample_time = sample_steps * timestep
    max_blocks = p.n_blocks
    if p.target_error is not None and tracer is None:
        max_blocks = max(p.n_blocks, p.max_blocks or 4 * p.n_blocks)
    return {
        "every": every, "sample_steps": sample_steps, "n_blocks": p.n_blocks,
        "max_blocks": max_blocks,
        "samples_per_block": samples_per_block,
        "block_steps": samples_per_block * sample_steps,
        "max_lag": max(2, int(round(p.msd_max_lag / sample_time))),
        "origin_every": max(1, int(round(p.msd_origin_interval / sample_time))),
    }


def profile_bin_edges(case: ChuteCase) -> np.ndarray:
    """Edges (d) of the bins of width ``bin_width`` from the base (y = 0) up to
    :data:`PROFILE_TOP_OVER_HEIGHT` × H (at least :data:`MIN_PROFILE_BINS` bins)."""
    w = case.bin_width
    top = max(PROFILE_TOP_OVER_HEIGHT * case.height, MIN_PROFILE_BINS * w)
    n_bins = int(math.ceil(top / w))
    return np.arange(n_bins + 1) * w


def _pick(cls, values: dict):
    names = {f.name for f in dataclass_fields(cls)}
    return cls(**{k: v for k, v in values.items() if k in names})


def chute_case(config: dict) -> ChuteCase:
    """The :class:`ChuteCase` of a case configuration (:func:`analysis.campaign.config.case_config`)."""
    point = config["case"]
    study = point["study"]
    protocol = _pick(Protocol, config["protocol"])
    tracer = None
    if study == "tracer":
        settings = config["tracer"]
        tracer = _pick(TracerSetup, {**settings, "height": point["tracer_height"]})
        protocol.n_blocks = int(settings["runs"])
    warm_start = config.get("continuum") or {}
    return ChuteCase(
        name=config["name"], study=study, theta_deg=float(point["theta_deg"]),
        height=float(config["height"]), length_x=float(config["box"]["length_x"]),
        length_z=float(config["box"]["length_z"]),
        mass_ratio=float(point.get("mass_ratio", 1.0)),
        heavy_fraction=float(point.get("heavy_fraction", 0.0)),
        seed=int(config["seed"]), bin_width=float(config["bin_width"]),
        contact=_pick(ContactModel, config["contact"]), protocol=protocol, tracer=tracer,
        initial_arrangement=config.get("initial_arrangement", "heavy_on_top"),
        warm_start_b=warm_start.get("b"), warm_start_c=warm_start.get("c"),
        warm_start_shift=float(config.get("warm_start_shift", 0.0)),
        warm_start_rheology=warm_start.get("rheology"), warm_start_c_of_phi=warm_start.get("c_of_phi"))
