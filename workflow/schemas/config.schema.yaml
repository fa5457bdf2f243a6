$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  Configuration of the density-segregation campaign (Tripathi & Khakhar 2013). All
  quantities are dimensionless: mass m_L, length d, time (d/g)^0.5, force m_L g.
type: object
additionalProperties: false
required: [scenes]
properties:
  scene:
    type: string
    default: quick
    description: name of the scene to run (a key of `scenes`); `--config scene=NAME`
  finished_only:
    enum: [true, false, "true", "false"]
    default: false
    description: >
      `--config finished_only=true`: the analysis and report of the scene's cases finished
      so far (their fields.nc under results/<scene>/, or adopted from the scene's adopt_from
      folder), no new chute case: an interim report of a scene still running, or the publication of
      a scene whose cases finish one at a time (reference_mixtures)
  scenes:
    type: object
    minProperties: 1
    description: named scenes, each a complete set-up of the campaign
    additionalProperties: {$ref: "#/$defs/scene"}
$defs:
  positive: {type: number, exclusiveMinimum: 0}
  angle_list:
    type: array
    minItems: 1
    items: {type: number, description: "chute inclination theta in degrees"}
    description: inclinations theta (degrees)
  scene:
    type: object
    additionalProperties: false
    required: [box, bin_width, seed, contact, protocol, studies]
    properties:
      description: {type: string, description: what the scene is for}
      box:
        type: object
        additionalProperties: false
        required: [length_x, length_z]
        description: periodic box lengths in the flow (x) and neutral (z) directions, in d
        properties:
          length_x: {type: number, minimum: 3, description: "box length along the flow, d (paper 20)"}
          length_z: {type: number, minimum: 3, description: "box width along the neutral direction, d (paper 20)"}
      bin_width: {type: number, exclusiveMinimum: 0, maximum: 5, description: "width of the y bins of the fields, d (default 1)"}
      seed: {type: integer, minimum: 1, description: "seed of the base packing, lattice and velocities"}
      stability:
        type: object
        additionalProperties: false
        required: [normal_stiffness, timestep_fraction]
        description: numerical-stability study of the contact model (rule stability_study)
        properties:
          normal_stiffness: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}, description: "k_n values, m_L g / d"}
          timestep_fraction: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0, maximum: 0.05}, description: "dt / t_c values of the lightest pair"}
          mass_ratios: {type: array, items: {type: number, minimum: 1}, default: [3, 20, 50], description: "heavy masses of the light-heavy collisions"}
          gas:
            type: object
            additionalProperties: false
            description: elastic frictionless gas in a periodic cube
            properties:
              n_atoms: {type: integer, minimum: 10, description: "particles in the cube"}
              packing_fraction: {type: number, exclusiveMinimum: 0, maximum: 0.45, description: "solids fraction of the gas"}
              speed: {type: number, exclusiveMinimum: 0, description: "r.m.s. speed, (g d)^0.5"}
              collisions_per_particle: {type: number, exclusiveMinimum: 0, description: "collisions per particle to run"}
              seed: {type: integer, minimum: 1}
          chute:
            type: object
            additionalProperties: false
            description: short chute spin-up measuring the largest overlap
            properties:
              height: {type: number, exclusiveMinimum: 1, description: "layer height, d"}
              duration: {type: number, exclusiveMinimum: 0, description: "spin-up time, (d/g)^0.5"}
      checkpoint_seconds: {type: number, minimum: 0, default: 300, description: "wall seconds between checkpoints (LAMMPS restart + averaging state) of a running case; how a case runs, not what it computes (changing it reruns nothing)"}
      progress_seconds: {type: number, exclusiveMinimum: 0, default: 30, description: "wall seconds between progress lines (step, simulated time, ETA) in a case's log; changing it reruns nothing"}
      drag_from: {type: string, description: "a scene without a tracer study takes c and c(phi) from this drag fit of another scene (e.g. reference/fits/drag.nc, the committed reference's tracer study) instead of the configured continuum.c; a path from the repository root"}
      rheology_from: {type: string, description: "a scene without its own rheology fit (fewer than four base flows of its friction) runs the continuum predictor a second time, beside the paper's table 2, with the mu(I), phi(I) and a of this fit file of another scene (e.g. reference/fits/rheology.json, this DEM's rheology); a path from the repository root"}
      boundary_layers_from: {type: string, description: "the calibrated predictor takes the boundary layers near the base and the free surface (phi/phi_bulk, I/I_bulk, the slip length) from a base flow at each mixture's inclination and friction: the scene's own, else the one in this folder of a published scene (e.g. reference/base); without either the calibrated predictor has a uniform layer; a path from the repository root"}
      flow_series_from: {type: string, description: "a folder of flow series (analysis.campaign flow-series: the v_x, n and kinetic-energy segments of a rerun's bracket, <case>.nc); a mixture whose fields hold no flow series of their own (run before they were recorded) takes its v_x, shear-rate and phi errors in the comparison from its file there, with their correlation; a path from the repository root"}
      rerun_published:
        type: array
        items: {type: string}
        description: "cases published in the adopt_from folder that are not adopted but run again with the scene's configuration (e.g. a mixture that did not certify there under an older protocol); publishing the new run replaces its record in cases.json"
      extend_equilibration:
        type: object
        additionalProperties: {type: number, exclusiveMinimum: 0}
        description: "cases whose equilibration cap (protocol.max_equilibration_time) is raised to this time, (d/g)^0.5, to continue a run stopped before its cap (a pack): the checkpoint's fingerprint leaves the cap out, so the run resumes and goes on past the old cap; a published case must also be in rerun_published; nothing else of the case changes"
      end_equilibration:
        type: object
        additionalProperties: {type: number, exclusiveMinimum: 0}
        description: "cases whose equilibration ends at this time, (d/g)^0.5, below the scene's cap: a mixture whose forecast does not fit its budget is ended there without a verdict (it runs its production, is published not certified, and keeps its checkpoint at that time); removing the entry continues it, for the checkpoint's fingerprint leaves the cap out; a published case must also be in rerun_published; nothing else of the case changes"
      adopt_from: {type: string, description: "a folder this scene was published to (e.g. reference_mixtures): every mixture published there, with its configuration recorded in its cases.json, is a finished output (copied by rule adopt_mixture, never rerun; analysis.campaign.adopt), so that adding a mixture runs only it; a path from the repository root"}
      mpi_ranks: {type: integer, minimum: 1, default: 1, description: "MPI ranks of every DEM case (Snakemake resources `tasks` and `mpi`; 1 runs without mpiexec); changing it reruns nothing"}
      base_thickness: {type: number, exclusiveMinimum: 0, maximum: 3, default: 1.2, description: "thickness of the rough base slice, d (paper 1.2)"}
      contact:
        type: object
        additionalProperties: false
        required: [normal_stiffness, restitution, friction]
        description: L3 contact model of Silbert et al. (2001)
        properties:
          normal_stiffness: {type: number, exclusiveMinimum: 0, description: "k_n in m_L g / d (paper 2e5)"}
          restitution: {type: number, exclusiveMinimum: 0, maximum: 1, description: "normal restitution e_n for every pair (paper 0.88)"}
          friction: {type: number, minimum: 0, description: "Coulomb coefficient mu_p (paper 0.5)"}
          tangential_stiffness_ratio: {type: number, exclusiveMinimum: 0, default: 0.2857142857142857, description: "k_t / k_n (paper 2/7)"}
          timestep_fraction: {type: number, exclusiveMinimum: 0, maximum: 0.05, default: 0.02, description: "dt / t_c of the lightest pair (paper 1/50; at most 1/20)"}
      protocol:
        type: object
        additionalProperties: false
        description: run lengths and averaging, times in (d/g)^0.5
        required: [spinup_time, segment_time, steady_window, min_equilibration_time, max_equilibration_time, production_time, n_blocks, sample_interval]
        properties:
          spinup_theta_deg: {type: number, default: 30, description: "inclination of the spin-up, degrees (paper 30)"}
          spinup_time: {type: number, minimum: 0, description: "duration of the spin-up at 30 degrees"}
          segment_time: {type: number, exclusiveMinimum: 0, description: "length of one steady-state check segment"}
          steady_window: {type: integer, minimum: 4, description: "segments compared by the steady-state test"}
          min_equilibration_time: {type: number, minimum: 0, description: "equilibration before the first steady-state test"}
          max_equilibration_time: {type: number, exclusiveMinimum: 0, description: "longest equilibration; then the case is flagged"}
          energy_tolerance: {type: number, exclusiveMinimum: 0, default: 0.03, description: "relative kinetic-energy drift accepted as steady"}
          profile_tolerance: {type: number, exclusiveMinimum: 0, default: 0.03, description: "RMS change of f(y) accepted as steady"}
          jam_energy: {type: number, exclusiveMinimum: 0, description: "kinetic energy per particle below which a layer is jammed; unset: 0.001 (no schema default, so that finished cases keep their recorded parameters)"}
          separation_tolerance: {type: number, exclusiveMinimum: 0, default: 0.02, description: "change of the light-minus-heavy centre-of-mass height (d) between the window halves accepted as steady"}
          production_time: {type: number, exclusiveMinimum: 0, description: "length of the averaging window (base, mixture)"}
          n_blocks: {type: integer, minimum: 2, description: "blocks of the production window (block-average errors)"}
          sample_interval: {type: number, exclusiveMinimum: 0, description: "interval of per-atom samples (MSD, T_K, contact forces)"}
          average_every_steps: {type: integer, minimum: 1, default: 50, description: "steps between LAMMPS ave/chunk samples"}
          msd_max_lag: {type: number, exclusiveMinimum: 0, default: 3.0, description: "longest MSD lag"}
          msd_fit_start: {type: number, minimum: 0, default: 0.5, description: "start of the linear MSD fit (diffusive regime)"}
          msd_origin_interval: {type: number, exclusiveMinimum: 0, default: 1.0, description: "interval between MSD time origins"}
          target_error: {type: number, exclusiveMinimum: 0, description: "convergence-aware stopping: run further blocks until the relative error of the bulk velocity (and the RMS error of f) is below this"}
          max_blocks: {type: integer, minimum: 2, description: "largest number of production blocks with target_error (default 4 n_blocks)"}
          nominal_packing_fraction: {type: number, minimum: 0.3, maximum: 0.64, default: 0.58, description: "phi used to turn the layer height H into a particle number"}
      studies:
        type: object
        additionalProperties: false
        description: the studies this scene runs (only these rules run)
        properties:
          base:
            type: object
            additionalProperties: false
            required: [height, sweeps]
            properties:
              height: {type: number, exclusiveMinimum: 2, description: "layer height H of the light layer, d (paper 20)"}
              sweeps:
                type: array
                minItems: 1
                items:
                  type: object
                  additionalProperties: false
                  required: [theta_deg]
                  properties:
                    theta_deg: {$ref: "#/$defs/angle_list"}
                    friction: {type: array, minItems: 1, items: {type: number, minimum: 0}, description: "mu_p values (tables 3-4)"}
          mixture:
            type: object
            additionalProperties: false
            required: [height, sweeps]
            properties:
              height: {type: number, exclusiveMinimum: 2, description: "layer height H of the mixture, d (paper 25)"}
              initial_arrangement: {type: string, enum: [heavy_on_top, heavy_on_bottom, mixed, predicted, predicted_flowing, predicted_below, predicted_above, heavy_on_bottom_flowing], default: heavy_on_top, description: "initial placement of heavy particles (one-sided certification): heavy_on_top (paper), heavy_on_bottom, mixed (random), predicted (heavy lattice sites drawn from the continuum model's f(y)), predicted_flowing (light-only spin-up, then heavy masses drawn by height from the prediction), predicted_below / predicted_above (the same from the prediction shifted down / up by bracket.shift), heavy_on_bottom_flowing (light-only spin-up, then the heavy masses to the lowest particles: complete segregation); targeted_over / targeted_under (bracket starts only: light-only spin-up, then heavy masses drawn so that Delta y / y-bar hits the estimate plus / minus bracket.target_offset, analysis.dem.targeted)"}
              certification:
                type: string
                enum: [one_sided, bracket]
                default: one_sided
                description: "how a mixture's steady state is certified: one_sided (one run from initial_arrangement, steady when its own drift is within its noise or tolerances) or bracket (two runs at once from bracket.starts, on opposite sides of the steady state, steady only when they agree within their errors; needs 2 cores per case)"
              bracket:
                type: object
                default: {}
                additionalProperties: false
                description: the two starts of a bracketed mixture and the precision they must reach
                properties:
                  starts: {type: array, minItems: 2, maxItems: 2, items: {type: string, enum: [heavy_on_top, heavy_on_bottom, mixed, predicted, predicted_flowing, predicted_below, predicted_above, heavy_on_bottom_flowing, targeted_over, targeted_under]}, default: [predicted_below, predicted_above], description: "initial arrangements of the two starts (production continues from the first)"}
                  shift: {type: number, minimum: 0, default: 2.0, description: "d by which predicted_below / predicted_above shift the predicted f(y) down / up"}
                  shift_above: {type: [number, "null"], minimum: 0, default: null, description: "d by which predicted_above shifts the predicted f(y) up, where it differs from shift (null: shift); the under-segregated side relaxes slower in the DEM, so it may start nearer"}
                  precision: {type: number, exclusiveMinimum: 0, default: 0.02, description: "largest RMS standard error of each start's bulk f(y) over the test window"}
                  separation_precision: {type: number, exclusiveMinimum: 0, default: 0.05, description: "largest standard error of each start's segregation order parameter over the test window, d"}
                  rule: {type: [string, "null"], enum: [sign, power, null], default: null, description: "stopping rule (analysis.dem.bracket.RULES): sign (unset: the test window from the scatter of f alone, the straddle a sign test on each start's first segment) or power (the window sized for the correlated error, n = g (sigma/p)^2, and the powered straddle test over each start's first straddle_segments segments)"}
                  straddle_segments: {type: [integer, "null"], minimum: 2, default: null, description: "segments of each start's early mean in the powered straddle test (unset: 10)"}
                  straddle_z: {type: [number, "null"], exclusiveMinimum: 0, default: null, description: "z each start's early offset from the common value must reach, with opposite signs (unset: 2)"}
                  target_offset: {type: [number, "null"], exclusiveMinimum: 0, exclusiveMaximum: 0.5, default: null, description: "relative offset of the targeted starts' Delta y / y-bar from the estimate (targeted_over: above, targeted_under: below; unset: 0.01)"}
                  target_along: {type: [string, "null"], enum: [theta_deg, mass_ratio, heavy_fraction, null], default: null, description: "the predictor's miss at the case from a least-squares line of the target_from mixtures' misses along this sweep variable (needs two distinct values among them; may extrapolate), instead of their mean (unset)"}
                  target_from: {type: [array, "null"], items: {type: string}, default: null, description: "fields.nc of certified mixtures (from the repository root) whose measured Delta y / y-bar against the prediction corrects the targeted starts' estimate (analysis.dem.targeted); unset: the prediction alone"}
                  retarget_from: {type: [string, "null"], default: null, description: "folder (from the repository root) of retarget records, <case>.json (python -m analysis.campaign retarget): a case with a record takes its estimate from its own earlier pair that could not straddle the steady state, instead of target_from; unset: none"}
              sweeps:
                type: array
                minItems: 1
                items:
                  type: object
                  additionalProperties: false
                  required: [theta_deg, mass_ratio, heavy_fraction]
                  properties:
                    theta_deg: {$ref: "#/$defs/angle_list"}
                    mass_ratio: {type: array, minItems: 1, items: {type: number}, description: "m_H / m_L"}
                    heavy_fraction: {type: array, minItems: 1, items: {type: number}, description: "total number fraction f_T of heavy particles"}
          tracer:
            type: object
            additionalProperties: false
            required: [sweeps, runs]
            properties:
              per_run: {type: [integer, "null"], minimum: 1, default: null, description: "tracers per run; null = paper's dilution (16 per 400 d^2)"}
              runs: {type: integer, minimum: 2, description: "independent tracer selections per case (blocks)"}
              discard_time: {type: number, minimum: 0, default: 2.0, description: "time discarded after the mass change (paper 2)"}
              record_time: {type: number, exclusiveMinimum: 0, default: 2.0, description: "recording time per run (paper 2)"}
              separation_time: {type: number, minimum: 0, default: 2.0, description: "plain flow between runs"}
              min_separation: {type: number, minimum: 0, default: 3.0, description: "smallest in-plane distance between tracers, d"}
              sample_steps: {type: integer, minimum: 1, description: "steps between the samples of a recorded tracer's contact force; unset: 20 (no schema default, so that finished cases keep their recorded parameters)"}
              sweeps:
                type: array
                minItems: 1
                items:
                  type: object
                  additionalProperties: false
                  required: [theta_deg, mass_ratio, tracer_height]
                  properties:
                    theta_deg: {$ref: "#/$defs/angle_list"}
                    mass_ratio: {type: array, minItems: 1, items: {type: number}, description: "tracer mass m_H / m_L"}
                    tracer_height: {type: array, minItems: 1, items: {type: number}, description: "tracer slab height y0, d"}
                    record_time: {type: number, exclusiveMinimum: 0, description: "this sweep's recording time per run (e.g. a doubled window to check the paper's 2); its cases are named _rec<time> and are a window check, not part of the c fit; unset: the study's record_time"}
                    runs: {type: integer, minimum: 2, description: "this sweep's runs per case; unset: the study's runs"}
      continuum:
        type: object
        default: {}
        additionalProperties: false
        description: >
          configured coefficients of the continuum predictor (section 3.3); the fitted b and
          c(phi) replace them, except b in a scene without mixtures and c in a scene without
          tracers
        properties:
          b: {type: number, exclusiveMinimum: 0, description: "diffusivity slope D = b gamma_dot; unset: the paper's b (analysis.core.paper.DIFFUSIVITY_SLOPE, filled by analysis.campaign.config.checked_config)"}
          c: {type: number, exclusiveMinimum: 0, description: "Stokes drag coefficient; unset: the paper's c (analysis.core.paper.DRAG_COEFFICIENT, filled by analysis.campaign.config.checked_config)"}
      analysis:
        type: object
        default: {}
        additionalProperties: false
        description: fits of b and c, predictor-vs-DEM comparison and report (section 4)
        properties:
          rheology_theta_max: {type: number, exclusiveMinimum: 0, maximum: 90, default: 90, description: "the steepest base flow (degrees) the rheology fit (mu(I), phi(I), a) takes; steeper flows are compared with the fitted laws, not fitted (90: every flow)"}
          bulk_exclusion: {type: number, minimum: 0, default: 3.0, description: "bins within this distance of the base and of the free surface are left out of every fit and comparison, d (paper ~3)"}
          surface_ratio: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.5, description: "the free surface is where phi drops below this fraction of its bulk value"}
          error_floor: {type: number, minimum: 0, maximum: 1, default: 0.2, description: "smallest per-point error in a weighted fit, as a fraction of the median point error"}
          heavy_fraction_limit: {type: number, minimum: 0, exclusiveMaximum: 0.5, default: 0.05, description: "smallest number fraction of a species for its per-bin D to enter the b fit; the segregation check (figs 13-14) uses bins with limit < f < 1 - limit"}
          target_relative_error: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.02, description: "relative standard error of b (and c) whose wall time the report states"}
          drag_fit_heights: {type: [array, "null"], minItems: 1, items: {type: number, exclusiveMinimum: 0}, default: null, description: "tracer heights y0 whose cases enter the fit of c; the other heights are drawn in fig 4 only (the paper drops y = 6 and 18 from c); null: every height whose tracers' mean lies in the bulk"}
          msd_strain_window: {type: [array, "null"], minItems: 2, maxItems: 2, items: {type: number, minimum: 0}, default: null, description: "[min, max] strain shear_rate * lag over which each bin's MSD is fitted for D (refitted from the stored block MSD; bins whose window holds fewer than 5 lags have no D); null: the DEM job's time window [msd_fit_start, msd_max_lag]"}
