"""The one catalogue of the campaign's output variables: units and long names (CF-1.8).

Every NetCDF file the campaign writes takes ``units``, ``long_name`` and ``reduced_units`` of
each variable and coordinate from :data:`CATALOGUE`, through :func:`describe`, so one name has
one meaning, one unit and one long name in every file.

Units in the output files
-------------------------
The campaign is dimensionless: mass in m_L (the light particle's mass), length in d (the
particle diameter), time in (d/g)^0.5, force in m_L g (table 1 of the paper).  A CF unit string
such as ``d`` or ``(g d)^0.5`` would be read by udunits or pint as *day* and *gram*, so a
reduced quantity is stored with

* ``units: "1"`` (a pure number, which it is), and
* ``reduced_units``: the combination of the scales it is measured in, e.g. ``"(g d)^0.5"`` for a
  velocity, ``"m_L g / d^2"`` for a stress.

Genuinely dimensionless quantities (φ, f, μ_p, c, b, ratios, counts, flags) have ``units: "1"``
and no ``reduced_units``; wall-clock times have ``units: "s"``; angles ``units: "degree"``.
String variables (case names, notes) have a ``long_name`` and no ``units``.

Derived names follow fixed rules (:func:`metadata`): ``<name>_stderr`` is the block-average
standard error of ``<name>`` (same units); ``dem_``, ``predicted_``, ``difference_``,
``flagged_`` and ``block_`` prefixes qualify a catalogued name.
"""

from __future__ import annotations

from dataclasses import dataclass

import xarray as xr

#: attribute that names the reduced unit of a quantity stored with units "1"
REDUCED_UNITS_ATTRIBUTE = "reduced_units"

#: the global attribute that explains the convention in every file
REDUCED_UNITS_CONVENTION = (
    "Dimensionless (reduced) units of Tripathi & Khakhar (2013), table 1: mass m_L (mass of a "
    "light particle), length d (particle diameter), time (d/g)^0.5 with g the acceleration of "
    "gravity, force m_L g. A variable measured in these scales has units '1' and an attribute "
    "reduced_units naming the scale, e.g. reduced_units '(g d)^0.5' for a velocity in units of "
    "(g d)^0.5; units 's' are wall-clock seconds, units 'degree' are angles.")


@dataclass(frozen=True)
class Variable:
    """Metadata of one output variable.

    ``units`` is the CF unit string ("1", "s", "degree", or None for strings);
    ``reduced_units`` the campaign scale of a reduced quantity (then ``units`` is "1").
    """

    long_name: str
    units: str | None = "1"
    reduced_units: str | None = None

    def attrs(self) -> dict:
        out = {"long_name": self.long_name}
        if self.units is not None:
            out["units"] = self.units
        if self.reduced_units is not None:
            out[REDUCED_UNITS_ATTRIBUTE] = self.reduced_units
        return out


def _number(long_name):
    return Variable(long_name)


def _reduced(reduced_units, long_name):
    return Variable(long_name, "1", reduced_units)


def _seconds(long_name):
    return Variable(long_name, "s")


def _degrees(long_name):
    return Variable(long_name, "degree")


def _label(long_name):
    return Variable(long_name, None)


LENGTH, TIME, VELOCITY, RATE = "d", "(d/g)^0.5", "(g d)^0.5", "(g/d)^0.5"
STRESS, FORCE, ENERGY = "m_L g / d^2", "m_L g", "m_L g d"
DIFFUSIVITY, VISCOSITY = "d (g d)^0.5", "m_L (g/d^3)^0.5"

CATALOGUE: dict[str, Variable] = {
    # coordinates and labels
    "y": _reduced(LENGTH, "height above the base"),
    "y_bounds": _reduced(LENGTH, "bin edges, height above the base"),
    "lag_time": _reduced(TIME, "time lag of the mean square displacement"),
    "time": _reduced(TIME, "time since the start of the segregation"),
    "block": _number("index of the production block (tracers: the run in which the tracer was followed)"),
    "segment": _number("index of the equilibration segment"),
    "equilibration_time_axis": _reduced(TIME, "time since the inclination was set"),
    "prefix": _number("blocks averaged (first k)"),
    "inclination": _degrees("inclination theta"),
    "normal_stiffness": _reduced("m_L g / d", "normal stiffness k_n"),
    "timestep_fraction": _number("time step / contact time t_c of the lightest pair"),
    "pair": _label("colliding masses m_1 : m_2"),
    "case": _label("DEM case"),
    "base_case": _label("DEM base-flow case"),
    "tracer_case": _label("DEM tracer case"),
    "study": _label("DEM study of the case"),
    "species": _label("particle species (light or heavy)"),
    "stress_component": _label("component of the per-atom stress"),
    "field": _label("field of the fields file"),
    "field_error_kind": _label("relative or absolute error of the field"),
    "variable": _label("compared field"),
    "variable_units": _label("reduced units of each compared field"),
    "steady_state_status": _label("steady-state status of the case"),
    "reason": _label("why the case is used or left out"),
    "note": _label("remarks on the fit of the inclination"),
    # case parameters
    "theta_deg": _degrees("inclination theta"),
    "mass_ratio": _number("mass ratio m_H / m_L"),
    "heavy_fraction_total": _number("total number fraction of heavy particles f_T"),
    "friction": _number("interparticle friction coefficient mu_p"),
    # fields (section 2, 4)
    "packing_fraction": _number("solids volume fraction phi"),
    "number_density": _reduced("d^-3", "number density of particle centres"),
    "number_density_heavy": _reduced("d^-3", "number density of heavy particle centres"),
    "number_density_light": _reduced("d^-3", "number density of light particle centres"),
    "heavy_fraction": _number("number fraction of heavy particles f"),
    "velocity_x": _reduced(VELOCITY, "mean flow velocity v_x"),
    "velocity_x_heavy": _reduced(VELOCITY, "mean flow velocity v_x of heavy particles"),
    "velocity_x_light": _reduced(VELOCITY, "mean flow velocity v_x of light particles"),
    "shear_stress": _reduced(STRESS, "shear stress tau_xy (paper sign, negative)"),
    "normal_stress_yy": _reduced(STRESS, "normal stress sigma_yy (Cauchy sign, compressive < 0)"),
    "pressure": _reduced(STRESS, "pressure P = -trace(sigma)/3"),
    "shear_rate": _reduced(RATE, "shear rate dv_x/dy"),
    "viscosity": _reduced(VISCOSITY, "viscosity eta = |tau_xy| / shear rate"),
    "inertial_number": _number("inertial number I = shear rate / sqrt(P / rho_mix)"),
    "diffusivity": _reduced(DIFFUSIVITY, "self-diffusivity D in y"),
    "diffusivity_heavy": _reduced(DIFFUSIVITY, "self-diffusivity in y of heavy particles"),
    "diffusivity_light": _reduced(DIFFUSIVITY, "self-diffusivity in y of light particles"),
    "granular_temperature": _reduced(ENERGY, "kinetic granular temperature T_K (eq. 4.1)"),
    "fluctuation_velocity_sq_heavy": _reduced("g d", "mean square fluctuation velocity u_H^2"),
    "fluctuation_velocity_sq_light": _reduced("g d", "mean square fluctuation velocity u_L^2"),
    "contact_force_y": _reduced(FORCE, "mean y-force from contacts per particle (buoyancy F_b)"),
    "contact_force_y_normal": _reduced(FORCE, "normal-contact part of the mean y contact force F_n"),
    "contact_force_y_tangential": _reduced(FORCE, "tangential-contact part of the mean y contact force F_t"),
    "mean_square_displacement_heavy": _reduced("d^2", "y mean square displacement of heavy particles by starting bin"),
    "mean_square_displacement_light": _reduced("d^2", "y mean square displacement of light particles by starting bin"),
    "effective_temperature": _reduced(ENERGY, "effective temperature T_E = c pi eta D (eq. 3.30)"),
    "mass_above": _reduced("m_L / d^2", "mass per unit area above y, M = int_y^H phi rho_mix dy"),
    # block means stored for re-averaging (fields.nc)
    "stress_sum": _reduced(ENERGY, "summed per-atom stress x volume (LAMMPS sign)"),
    "fluctuation_sq": _reduced("g d", "mean square fluctuation velocity by species"),
    "msd": _reduced("d^2", "mean square y displacement by species and starting bin"),
    "block_end_time": _reduced(TIME, "simulated time at the end of the block, from the start of production"),
    "block_wall_seconds": _seconds("wall-clock seconds from the start of production to the end of the block"),
    "block_samples": _number("per-atom samples taken in the block (MSD, T_K, forces)"),
    "equilibration_kinetic_energy": _reduced(ENERGY, "kinetic energy per flowing particle, segment mean during equilibration"),
    "equilibration_separation": _reduced(LENGTH, "segregation order parameter: centre-of-mass height of the light minus the heavy particles, segment mean during equilibration"),
    "equilibration_heavy_fraction": _number("heavy number fraction f(y), segment mean during equilibration"),
    "equilibration_velocity_x": _reduced(VELOCITY, "mean streamwise velocity v_x(y) of the flowing particles, segment mean during equilibration"),
    "equilibration_number_density": _reduced("d^-3", "number density of the flowing particles per bin, segment mean during equilibration"),
    "equilibration_mean_height": _reduced(LENGTH, "mean height of the flowing particles, segment mean during equilibration"),
    # ordering into planes (analysis.fields.ordering), one snapshot per segment or block
    "equilibration_layering_amplitude": _number("layering amplitude psi_y of the bulk (planes normal to y) at the end of the equilibration segment"),
    "equilibration_bond_order": _number("averaged Steinhardt q6 of the bulk (12 neighbours) at the end of the equilibration segment"),
    "block_layering_amplitude": _number("layering amplitude psi_y of the bulk (planes normal to y) at the end of the production block"),
    "block_bond_order": _number("averaged Steinhardt q6 of the bulk (12 neighbours) at the end of the production block"),
    # the approach to the segregated state against the model (analysis.comparison.transient)
    "history": _label("mixture case and start of an equilibration history"),
    "dem_relaxation_time": _reduced(TIME, "relaxation time tau of the DEM's segregation order parameter (exponential fit)"),
    "model_relaxation_time": _reduced(TIME, "relaxation time tau of the model's segregation order parameter from the DEM's first segment (exponential fit)"),
    "relaxation_time_ratio": _number("DEM over model relaxation time"),
    "model_height": _reduced(LENGTH, "layer height of the model: DEM solid height over the model's packing fraction"),
    # the two starts of a bracketed mixture (analysis.dem.bracket)
    "start": _label("initial arrangement of each start of the bracket"),
    "bracket_segment": _number("index of the equilibration segment of the bracket's starts"),
    "bracket_segment_time": _reduced(TIME, "time since the inclination was set, at the end of each segment of the bracket's starts"),
    "bracket_kinetic_energy": _reduced(ENERGY, "kinetic energy per flowing particle, segment mean during equilibration, of each start of the bracket"),
    "bracket_separation": _reduced(LENGTH, "segregation order parameter (light minus heavy centre-of-mass height), segment mean during equilibration, of each start of the bracket"),
    "bracket_mean_height": _reduced(LENGTH, "mean height of the flowing particles, segment mean during equilibration, of each start of the bracket"),
    "bracket_heavy_fraction": _number("heavy number fraction f(y), segment mean during equilibration, of each start of the bracket"),
    "segments_recorded": _number("equilibration segments of the start with a recorded flow series (analysis.campaign.flow_series)"),
    # the final configuration of each start of a mixture (analysis.fields.snapshot)
    "snapshot": _label("start of the mixture whose final configuration this is"),
    "particle": _number("LAMMPS atom ID"),
    "component": _label("Cartesian component: x flow direction, y normal to the base, z spanwise"),
    "layer_type": _number("particle species at the end of the start: 1 light, 2 heavy, 3 base (frozen)"),
    "layer_position": _reduced(LENGTH, "particle position at the end of the start"),
    "layer_velocity": _reduced(VELOCITY, "particle velocity at the end of the start"),
    "layer_radius": _reduced(LENGTH, "particle radius"),
    "layer_time": _reduced(TIME, "simulated time of the start's final configuration, from the start of its spin-up"),
    "layer_box_low": _reduced(LENGTH, "lower corner of the simulation box of the final configuration"),
    "layer_box_high": _reduced(LENGTH, "upper corner of the simulation box of the final configuration"),
    # tracers (section 4.1)
    "atom_id": _number("LAMMPS atom ID of the tracer"),
    "initial_height": _reduced(LENGTH, "tracer height at the start of the recording"),
    "final_height": _reduced(LENGTH, "tracer height at the end of the recording"),
    "mean_height": _reduced(LENGTH, "mean tracer height during the recording"),
    "tracer_height": _reduced(LENGTH, "initial tracer slab height y0"),
    "sinking_velocity": _reduced(VELOCITY, "sinking velocity v of the tracer (positive downwards)"),
    "mean_velocity_y": _reduced(VELOCITY, "time-averaged y velocity of the tracer"),
    "n_tracers": _number("tracers followed"),
    "n_runs": _number("independent runs"),
    "net_force": _reduced(FORCE, "net gravity minus buoyancy (m_H - 1) cos(theta), eq. 3.26"),
    "viscosity_times_velocity": _reduced("m_L g / d", "eta v (x axis of fig 4)"),
    "viscosity_recorded_over_base": _number("viscosity while the tracers were recorded over the base flow's, at the heights they crossed"),
    "reynolds_number": _number("Reynolds number Re = rho_m |v| / eta, rho_m = phi rho_L"),
    "runs_after_ordering": _number("tracer runs recorded after the case's own flow ordered (left out)"),
    "flow_velocity_drift": _number("largest relative departure of v_x at the tracer height over tenths of the runs used from the first tenth"),
    "flow_ordering_status": _label("ordering status of the tracer case's own flow while recorded (ordered, disordered, not_measured)"),
    "used": _number("1 if the entry enters the fit"),
    "c_pi": _number("slope c pi of (m_H - 1) cos(theta) against eta v (fig 4)"),
    "c": _number("Stokes-law drag coefficient c (eq. 3.6)"),
    "packing_fraction_of_inclination": _number("mean packing fraction at the tracer heights while recorded"),
    "packing_fraction_spread": _number("standard deviation of phi over the cases"),
    "n_cases": _number("cases used"),
    "chi2_reduced": _number("reduced chi-square of the fit"),
    "drag_coefficient": _number("Stokes drag coefficient c used"),
    "drag_coefficient_replicate": _number("c of the bin from the tracer fit refitted with one tracer run left out (jackknife replicate)"),
    "record_time": _reduced(TIME, "recording time of each tracer run"),
    "n_tracers_of_inclination": _number("tracers of the used cases of the inclination"),
    "n_masses": _number("distinct tracer masses m_H among the used cases of the inclination"),
    "free_fit_intercept": _reduced("m_L g / d", "intercept a of the free fit eta v = k (m_H - 1) cos(theta) + a (zero for eq. 3.28)"),
    "linearity": _label("'linear' if the free fit's intercept is within 2 sigma of zero, 'not linear' beyond, '' without three tracer masses"),
    "design_note": _label("tracer cases of the inclination kept out of the c fit by the scene's design: heights drawn in fig 4 only, window checks"),
    "window_reference": _label("tracer case of the same theta, m_H, y0 and the shortest recording time that a window-check case is compared with ('' for the others)"),
    "window_check": _label("tracer case recorded over a longer window than the case it checks"),
    "window_reference_case": _label("tracer case of the shortest recording time that the window check is compared with"),
    "window_verdict": _label("'unchanged' if eta v of the two windows differ by at most 2 sigma, else 'changed'"),
    "window_theta_deg": _degrees("inclination of the window check"),
    "window_record_time": _reduced(TIME, "recording time of the window-check case"),
    "window_reference_record_time": _reduced(TIME, "recording time of the case it checks"),
    "window_eta_v": _reduced("m_L g / d", "eta v of the window-check case"),
    "window_reference_eta_v": _reduced("m_L g / d", "eta v of the case it checks"),
    "window_difference": _reduced("m_L g / d", "eta v of the longer window minus eta v of the shorter"),
    "c_replicate": _number("c of the inclination refitted with one tracer run left out (jackknife replicate)"),
    "c_of_phi_intercept_replicate": _number("intercept of c(phi) refitted with one tracer run left out (jackknife replicate)"),
    "c_of_phi_slope_replicate": _number("slope dc/dphi refitted with one tracer run left out (jackknife replicate)"),
    # diffusivity fit (fig 12)
    "pair_diffusivity_light": _reduced(DIFFUSIVITY, "D_L of a bin where both species diffuse"),
    "pair_case": _label("mixture case of a bin where both species diffuse"),
    "pair_theta_deg": _degrees("inclination of the mixture of a bin where both species diffuse"),
    "pair_diffusivity_heavy": _reduced(DIFFUSIVITY, "D_H of the same bin"),
    "in_paper_subset": _number("1 for a point of the paper's fig-12 cases (theta = 25 deg, m_H 1.5-3, 50:50 mixture)"),
    "b_replicate": _number("pooled b of D = b shear rate refitted with one block left out (jackknife replicate)"),
    "b_paper_subset_replicate": _number("b of the paper's fig-12 cases refitted with one block left out (jackknife replicate)"),
    # effective temperature (figs 9, 11)
    "temperature_ratio": _number("temperature ratio T_E / T_K"),
    "in_bulk": _number("1 for the bulk bins"),
    # segregation check (figs 13-14)
    "segregation_gradient": _reduced("d^-1", "segregation gradient [f(1-f)]^-1 df/dy"),
    "inverse_effective_temperature": _reduced("(m_L g d)^-1", "inverse effective temperature 1/T_E"),
    "theory_slope": _reduced(FORCE, "theory slope -(m_H - 1) cos(theta), eq. 3.29"),
    "fitted_slope": _reduced(FORCE, "fitted slope through the origin"),
    "slope_ratio": _number("fitted slope / theory slope (1 expected)"),
    "heavy_fraction_block_stderr": _number("standard error of the heavy fraction from the spread of the production blocks alone"),
    "velocity_x_block_stderr": _reduced(VELOCITY, "standard error of v_x from the spread of the production blocks alone"),
    "shear_rate_block_stderr": _reduced(RATE, "standard error of the shear rate from the spread of the production blocks alone"),
    "packing_fraction_block_stderr": _number("standard error of the packing fraction from the spread of the production blocks alone"),
    "heavy_fraction_inefficiency": _number("statistical inefficiency of the heavy fraction's equilibration segment series (segments)"),
    "heavy_fraction_gradient_stderr": _reduced("d^-1", "standard error of df/dy of the production mean, from the equilibration segments' gradients"),
    "slope_ratio_drag_stderr": _number("part of the standard error of the slope ratio from the uncertainty of c (slope refitted with each jackknife replicate of the tracer fit)"),
    "slope_ratio_total_stderr": _number("standard error of the slope ratio, statistical and from c in quadrature"),
    "drag_coefficient_used": _number("c(phi) of the tracer fit averaged over the bins of the segregation check"),
    "drag_coefficient_implied": _number("c that puts the mixture on the theory's line: c_used / slope ratio"),
    "fit_chi2_reduced": _number("reduced chi-square of the slope fit"),
    "n_points": _number("bins in the slope fit"),
    # buoyancy (tables 3-4)
    "buoyancy_total_over_cos_theta": _number("F_b/cos(theta): mean y contact force per particle over cos(theta)"),
    "buoyancy_normal_over_cos_theta": _number("F_n/cos(theta): normal-contact part"),
    "buoyancy_tangential_over_cos_theta": _number("F_t/cos(theta): tangential-contact part"),
    "n_bulk_bins": _number("bulk bins averaged"),
    # prediction against DEM (figs 15-17)
    "rms_difference": _number("RMS of predicted minus DEM over the bulk bins (in the reduced units of the variable, variable_units)"),
    "max_abs_difference": _number("largest |predicted minus DEM| over the bulk bins (in the reduced units of the variable, variable_units)"),
    "rms_normalised_difference": _number("RMS of (predicted minus DEM) / combined standard error over the bulk; combined error sqrt(DEM stderr^2 + model band^2)"),
    "rms_normalised_difference_dem_only": _number("RMS of (predicted minus DEM) / DEM standard error over the bulk (model band left out)"),
    "model_band": _number("jackknife standard error of the prediction from the errors of the fitted b and c, RMS over the bulk bins (in the reduced units of the variable, variable_units)"),
    "heavy_centre_of_mass": _reduced(LENGTH, "centre of mass height of the heavy particles, sum of y f phi over sum of f phi"),
    "case_diffusivity_slope": _number("b of the case itself: D = f D_H + (1 - f) D_L fitted as b shear rate over its bulk bins"),
    "velocity_offset": _reduced(LENGTH, "offset delta of the predictor's no-slip plane above the DEM's y = 0: predicted v_x(y - delta) fitted to the DEM v_x over the bulk"),
    "velocity_offset_chi2_reduced": _number("reduced chi-square of the fit of the velocity offset"),
    "weight_fraction_above": _number("weight above the height over the layer's whole weight, M(y)/M(0), M = int_y^H phi rho_mix dy"),
    "heavy_fraction_on_dem_weight": _number("heavy number fraction of the predictor at the DEM's weight fraction above each bin, M/M(0) (the predicted f depends on M/M(0) only, eq. 4.2 with tau_xy = -sin(theta) M)"),
    "rms_difference_weight_fraction_above": _number("RMS over the bulk bins of the predicted minus the DEM's weight fraction above, M(y)/M(0), at equal heights (zero when the predictor's phi(y) spreads the layer's weight as the DEM's does)"),
    "rms_difference_on_dem_weight": _number("RMS over the bulk bins of the predicted f at the DEM's weight fraction above minus the DEM f"),
    "rms_normalised_difference_on_dem_weight": _number("RMS over the bulk of (predicted f at the DEM's weight fraction above minus DEM f) / combined standard error"),
    "heavy_centre_of_mass_on_dem_weight": _reduced(LENGTH, "centre of mass height of the heavy particles with the predicted f at the DEM's weight fraction above and the DEM phi"),
    # time-dependent continuum model
    "steady_heavy_fraction": _number("steady heavy fraction from predict() at the cell centres"),
    "distance_to_steady": _number("distance to the steady state E(t) = (1/H) int |f - f_steady| dy"),
    "heavy_inventory": _number("heavy inventory (1/H) int f dy"),
    "time_to_95_percent": _reduced(TIME, "first time at which E(t) <= 0.05 E(0)"),
    # error against run time (error_against_run_time.nc)
    "simulated_time": _reduced(TIME, "simulated production time of the first k blocks"),
    "wall_seconds": _seconds("wall-clock seconds of production up to block k"),
    "overhead_wall_seconds": _seconds("wall-clock seconds outside production (spin-up, equilibration)"),
    "field_error": _number("bulk-median standard error: relative (sigma/|X|) except heavy_fraction (absolute)"),
    "heavy_fraction_rms_difference": _number("RMS over the bulk of f_DEM(k blocks) - f_model"),
    "b": _number("diffusivity coefficient b of D = b shear rate, fitted on the first k blocks"),
    "b_wall_seconds": _seconds("production wall-clock seconds of the cases in the b fit, summed"),
    "b_simulated_time": _reduced(TIME, "simulated production time per case of the b fit"),
    "c_pooled": _number("weighted mean c over inclinations from the first k tracer runs"),
    "c_wall_seconds": _seconds("production wall-clock seconds of the tracer cases, summed"),
    "c_simulated_time": _reduced(TIME, "simulated production time per tracer case"),
    # time-step stability study
    "restitution": _number("measured normal restitution coefficient"),
    "restitution_error": _number("measured minus target restitution"),
    "contact_time_ratio": _number("measured contact time / analytic t_c"),
    "max_overlap": _reduced(LENGTH, "peak overlap of the head-on collision at unit impact speed"),
    "max_overlap_ratio": _number("peak overlap / analytic peak overlap"),
    "energy_drift": _number("relative drift of the total energy of the elastic gas"),
    "max_energy_deviation": _number("largest relative energy deviation seen in the elastic gas"),
    "collisions_per_particle": _number("collisions per particle during the gas run"),
    "chute_max_overlap": _reduced(LENGTH, "largest overlap during a 30 degree chute spin-up"),
    "stable": _number("1 where every stability criterion holds"),
}

#: prefix -> (catalogued name it qualifies -> long_name)
PREFIXES = {
    "dem_": lambda long_name: f"DEM {long_name}",
    "predicted_": lambda long_name: f"predicted {long_name} at the DEM bins",
    "difference_": lambda long_name: f"predicted minus DEM {long_name}",
    "flagged_": lambda long_name: f"{long_name} (cases without a steady state, not fitted)",
    "block_": lambda long_name: f"block mean of {long_name}",
}
STDERR_SUFFIX = "_stderr"


def metadata(name: str) -> Variable:
    """The catalogue entry of ``name``, with the ``_stderr`` and prefix rules applied.

    Raises KeyError for a name that is neither catalogued nor derived from a catalogued one.
    """
    if name in CATALOGUE:
        return CATALOGUE[name]
    if name.endswith(STDERR_SUFFIX):
        base = metadata(name[:-len(STDERR_SUFFIX)])
        return Variable(f"standard error of the {base.long_name}", base.units, base.reduced_units)
    for prefix, qualify in PREFIXES.items():
        if name.startswith(prefix):
            try:
                base = metadata(name[len(prefix):])
            except KeyError:
                continue
            return Variable(qualify(base.long_name), base.units, base.reduced_units)
    raise KeyError(f"output variable {name!r} is not in the catalogue (src/analysis/variables.py)")


def reduced_units(name: str) -> str:
    """The reduced unit of ``name`` for a label or table ("1" for a pure number)."""
    entry = metadata(name)
    return entry.reduced_units or entry.units or ""


def describe(ds: xr.Dataset) -> xr.Dataset:
    """Set ``units``, ``long_name`` and ``reduced_units`` of every variable and coordinate
    of ``ds`` from the catalogue (in place; returns ``ds``).  Other attributes stay."""
    for name in list(ds.variables):
        entry = metadata(str(name))
        variable = ds.variables[name]
        attrs = {k: v for k, v in variable.attrs.items()
                 if k not in ("units", "long_name", REDUCED_UNITS_ATTRIBUTE)}
        attrs.update(entry.attrs())
        if str(name).endswith(STDERR_SUFFIX):
            attrs.pop("cell_methods", None)  # CF has no standard-error cell method
        variable.attrs = attrs
    return ds
