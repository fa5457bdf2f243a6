# Campaign configuration (validated against workflow/schemas/config.schema.yaml).
# Units: mass m_L, length d, time (d/g)^0.5.  Pick a scene with
#   snakemake --cores 2 --config scene=reference
scene: quick

scenes:
  # ---------------------------------------------------------------------------------
  quick:
    description: >
      The default scene: the paper's main result in minutes on 2 cores, in thin layers of a
      small box. Base flows at 23 and 25 degrees (H = 10), one 50:50 m_H = 3 mixture at 25
      degrees (H = 6) certified by a bracket of two warm starts and compared with the
      continuum prediction, heavy tracers (m_H = 20) for c. Thin layers: see the README for
      which of its numbers to trust.
    box: {length_x: 6.0, length_z: 6.0}
    bin_width: 1.0
    seed: 2013
    contact: &paper_contact
      normal_stiffness: 200000.0
      restitution: 0.88
      friction: 0.5
      tangential_stiffness_ratio: 0.2857142857142857
      timestep_fraction: 0.02
    protocol:
      spinup_time: 5.0
      segment_time: 5.0
      steady_window: 6
      min_equilibration_time: 30.0
      max_equilibration_time: 900.0
      production_time: 30.0
      n_blocks: 5
      sample_interval: 0.1
      msd_max_lag: 2.0
      msd_fit_start: 0.5
      msd_origin_interval: 0.5
    stability:
      normal_stiffness: [200000.0, 20000000.0]
      timestep_fraction: [0.04, 0.02]
      mass_ratios: [3.0, 50.0]
      gas: {n_atoms: 100, packing_fraction: 0.3, speed: 10.0, collisions_per_particle: 1000.0}
      chute: {height: 6.0, duration: 2.0}
    studies:
      base:
        height: 10.0
        sweeps:
          - {theta_deg: [23.0, 25.0]}
      mixture:
        height: 6.0
        certification: bracket
        # the under-segregated start relaxes 2-3 times slower: it starts nearer; the powered
        # stopping rule (issue 34) certified it after 685 (d/g)^0.5 against 850 (sign rule)
        bracket: {starts: [predicted_below, predicted_above], shift: 1.0, shift_above: 0.5, rule: power}
        sweeps:
          - {theta_deg: [25.0], mass_ratio: [3.0], heavy_fraction: [0.5]}
      tracer:
        runs: 12
        per_run: 2
        sweeps:
          - {theta_deg: [25.0], mass_ratio: [20.0], tracer_height: [5.0]}
    # the predictor a second time with this DEM's rheology (reference/fits/rheology.json)
    rheology_from: reference/fits/rheology.json
    continuum: {b: 0.041, c: 3.0}
    # thin layers (H = 6-10 d): 1 d of bulk exclusion leaves 3-7 bins per case
    analysis: {bulk_exclusion: 1.0, target_relative_error: 0.02}

  # ---------------------------------------------------------------------------------
  reference:
    description: >
      The paper's first half in about 2 hours on 2 cores: base flows at 21-30 degrees
      (H = 20; phi(theta), F_b/cos(theta), this DEM's mu(I), phi(I) and a) and the tracer study of figs 4-5 at the
      paper's dilution: m_H = 20 at y0 = 10 and 14 at every inclination (c, its trend with
      phi, Re), recorded 4 (d/g)^0.5 at 22 and 24 degrees and 2 elsewhere (the protocol
      change of issue 21); the mass sweep m_H = 2, 10, 20 at 25 and 28 degrees and a neutral
      control m_H = 1 at 28 (linearity of eq. 3.28), y0 = 6 and 18 at 24-28 degrees (fig 4
      only) and a doubled recording window at 22 (8 against 4) and 28 degrees (4 against 2).
      The mixtures are the scene reference_mixtures.
    box: {length_x: 6.0, length_z: 6.0}
    bin_width: 1.0
    seed: 2013
    contact: *paper_contact
    protocol:
      spinup_time: 20.0
      segment_time: 10.0
      steady_window: 6
      min_equilibration_time: 100.0
      max_equilibration_time: 2500.0
      production_time: 100.0
      n_blocks: 5
      sample_interval: 0.1
      msd_max_lag: 4.0
      msd_fit_start: 1.0
      msd_origin_interval: 1.0
    stability:
      normal_stiffness: [200000.0, 2000000.0, 20000000.0]
      timestep_fraction: [0.04, 0.02, 0.01]
      mass_ratios: [3.0, 20.0, 50.0]
      gas: {n_atoms: 100, packing_fraction: 0.3, speed: 10.0, collisions_per_particle: 1000.0}
      chute: {height: 6.0, duration: 2.0}
    studies:
      base:
        height: 20.0
        sweeps:
          # 22-28: figs 3-5; 21-30 in steps of 1: the rheology fit (mu(I), phi(I), a)
          - {theta_deg: [21.0, 22.0, 23.0, 24.0, 25.0, 26.0, 27.0, 28.0, 29.0, 30.0]}
      tracer:
        runs: 48
        sweeps:
          # c at every inclination: the paper's m_H = 20 at the two heights it keeps at all θ.
          # At 22 and 24 deg the tracers sink less than 0.3 d in the paper's 2 (d/g)^0.5, within
          # the reach of cage rattling, and at 22 deg doubling the window changed eta v by
          # +0.88 +- 0.40 (2.2 sigma, reference of 6bad585): there they are recorded 4 (d/g)^0.5
          - {theta_deg: [22.0, 24.0], mass_ratio: [20.0], tracer_height: [10.0, 14.0], record_time: 4.0}
          - {theta_deg: [25.0, 26.0, 28.0], mass_ratio: [20.0], tracer_height: [10.0, 14.0]}
          # linearity of eta v in (m_H - 1) cos(theta): three masses at a middle and a fast θ
          - {theta_deg: [25.0, 28.0], mass_ratio: [2.0, 10.0], tracer_height: [10.0]}
          # a neutral control at the fast θ, where the free fit's intercept was 5 sigma from zero
          # (6bad585): zero net force, so its eta v is the drift the selection and the flow alone give
          - {theta_deg: [28.0], mass_ratio: [1.0], tracer_height: [10.0]}
          # near the base and the surface (fig 4 only: the paper drops them from c)
          - {theta_deg: [24.0, 25.0, 26.0, 28.0], mass_ratio: [20.0], tracer_height: [6.0, 18.0], runs: 16}
          # the protocol check: the window doubled at the slowest θ (8 against its 4) and at a
          # fast one (4 against 2)
          - {theta_deg: [22.0], mass_ratio: [20.0], tracer_height: [10.0], record_time: 8.0, runs: 32}
          - {theta_deg: [28.0], mass_ratio: [20.0], tracer_height: [10.0], record_time: 4.0}
    continuum: {b: 0.041, c: 3.0}
    # D fitted per bin over the lags of strain 0.5-1.5 (a window of fixed strain, not of
    # time: at 22 deg a time window of lags 1-4 gives b 24 % above lags 0.25-1, at 28 deg
    # 6 % below; README "MSD fit window"); c from y0 = 10 and 14 only (section 4.1); the
    # rheology fitted over the paper's dense range of base flows (22-29 deg, phi >= 0.51) and
    # 21, the 30 deg flow (phi 0.48) compared with it (reference/README.md)
    analysis: {bulk_exclusion: 3.0, target_relative_error: 0.02, msd_strain_window: [0.5, 1.5],
               drag_fit_heights: [10.0, 14.0], rheology_theta_max: 29.0}

  # ---------------------------------------------------------------------------------
  drag_mass_ratio:
    description: >
      Does c depend on the tracer mass (issue 33, point 3)? The reference scene's tracers at
      y0 = 10 at 25 and 28 degrees with four times its m_H = 2 tracers (192 runs) beside its
      m_H = 20 ones (48 runs), in the reference's box, protocol and seed: the m_H = 2 bend at
      28 degrees (eta v 0.45 +- 0.12 against 0.09 on the line through the origin, 3.1 sigma)
      confirmed or refuted at >= 5 sigma, and looked for at 25. About 40 min on 2 cores.
    box: {length_x: 6.0, length_z: 6.0}
    bin_width: 1.0
    seed: 2013
    contact: *paper_contact
    protocol:
      spinup_time: 20.0
      segment_time: 10.0
      steady_window: 6
      min_equilibration_time: 100.0
      max_equilibration_time: 2500.0
      production_time: 100.0
      n_blocks: 5
      sample_interval: 0.1
      msd_max_lag: 4.0
      msd_fit_start: 1.0
      msd_origin_interval: 1.0
    studies:
      base:
        height: 20.0
        sweeps:
          - {theta_deg: [25.0, 28.0]}
      tracer:
        runs: 48
        sweeps:
          - {theta_deg: [25.0, 28.0], mass_ratio: [20.0], tracer_height: [10.0]}
          - {theta_deg: [25.0, 28.0], mass_ratio: [2.0], tracer_height: [10.0], runs: 192}
    continuum: {b: 0.041, c: 3.0}
    analysis: {bulk_exclusion: 3.0, target_relative_error: 0.02, msd_strain_window: [0.5, 1.5],
               drag_fit_heights: [10.0]}

  drag_mass_ratio_seed2014:
    description: >
      The scene drag_mass_ratio again on an independent seed (2014: its own base flows and
      tracer trajectories) with 420 more m_H = 2 tracers at each of 25 and 28 degrees and 48
      m_H = 20 ones, pooled with drag_mass_ratio's 192 by benchmarks/drag_mass_ratio_pooled.py:
      612 m_H = 2 tracers per inclination exclude or confirm the earlier 28-degree bend
      (eta v excess 0.36 over the line through the origin) at >= 5 sigma (issue 33, point 3).
      About 62 min on 2 cores.
    box: {length_x: 6.0, length_z: 6.0}
    bin_width: 1.0
    seed: 2014
    contact: *paper_contact
    protocol:
      spinup_time: 20.0
      segment_time: 10.0
      steady_window: 6
      min_equilibration_time: 100.0
      max_equilibration_time: 2500.0
      production_time: 100.0
      n_blocks: 5
      sample_interval: 0.1
      msd_max_lag: 4.0
      msd_fit_start: 1.0
      msd_origin_interval: 1.0
    studies:
      base:
        height: 20.0
        sweeps:
          - {theta_deg: [25.0, 28.0]}
      tracer:
        runs: 48
        sweeps:
          - {theta_deg: [25.0, 28.0], mass_ratio: [20.0], tracer_height: [10.0]}
          - {theta_deg: [25.0, 28.0], mass_ratio: [2.0], tracer_height: [10.0], runs: 420}
    continuum: {b: 0.041, c: 3.0}
    analysis: {bulk_exclusion: 3.0, target_relative_error: 0.02, msd_strain_window: [0.5, 1.5],
               drag_fit_heights: [10.0]}

  drag_mass_ratio_seed2015:
    description: >
      The m_H = 2 bend looked for at 25 degrees with the statistics of 28 (issue 33, point 3):
      seed 2014's 25-degree tracer cases ordered in their last runs and are left out, so two
      more independent seeds (2015 here, 2016 beside it) give 210 m_H = 2 runs each at
      25 degrees only, with 48 m_H = 20 ones, pooled with the seed-2013 scene's 192 by
      benchmarks/drag_mass_ratio_pooled.py (612 in all). Tracer cases record their own
      flow's ordering, and runs after an onset are left out of the fit. About 50 min on one
      core; run both scenes at once, one core each.
    box: {length_x: 6.0, length_z: 6.0}
    bin_width: 1.0
    seed: 2015
    contact: *paper_contact
    protocol:
      spinup_time: 20.0
      segment_time: 10.0
      steady_window: 6
      min_equilibration_time: 100.0
      max_equilibration_time: 2500.0
      production_time: 100.0
      n_blocks: 5
      sample_interval: 0.1
      msd_max_lag: 4.0
      msd_fit_start: 1.0
      msd_origin_interval: 1.0
    studies:
      base:
        height: 20.0
        sweeps:
          - {theta_deg: [25.0]}
      tracer:
        runs: 48
        sweeps:
          - {theta_deg: [25.0], mass_ratio: [20.0], tracer_height: [10.0]}
          - {theta_deg: [25.0], mass_ratio: [2.0], tracer_height: [10.0], runs: 210}
    continuum: {b: 0.041, c: 3.0}
    analysis: {bulk_exclusion: 3.0, target_relative_error: 0.02, msd_strain_window: [0.5, 1.5],
               drag_fit_heights: [10.0]}

  drag_mass_ratio_seed2016:
    description: >
      The m_H = 2 bend looked for at 25 degrees with the statistics of 28 (issue 33, point 3):
      seed 2014's 25-degree tracer cases ordered in their last runs and are left out, so two
      more independent seeds (2016 here, 2015 beside it) give 210 m_H = 2 runs each at
      25 degrees only, with 48 m_H = 20 ones, pooled with the seed-2013 scene's 192 by
      benchmarks/drag_mass_ratio_pooled.py (612 in all). Tracer cases record their own
      flow's ordering, and runs after an onset are left out of the fit. About 50 min on one
      core; run both scenes at once, one core each.
    box: {length_x: 6.0, length_z: 6.0}
    bin_width: 1.0
    seed: 2016
    contact: *paper_contact
    protocol:
      spinup_time: 20.0
      segment_time: 10.0
      steady_window: 6
      min_equilibration_time: 100.0
      max_equilibration_time: 2500.0
      production_time: 100.0
      n_blocks: 5
      sample_interval: 0.1
      msd_max_lag: 4.0
      msd_fit_start: 1.0
      msd_origin_interval: 1.0
    studies:
      base:
        height: 20.0
        sweeps:
          - {theta_deg: [25.0]}
      tracer:
        runs: 48
        sweeps:
          - {theta_deg: [25.0], mass_ratio: [20.0], tracer_height: [10.0]}
          - {theta_deg: [25.0], mass_ratio: [2.0], tracer_height: [10.0], runs: 210}
    continuum: {b: 0.041, c: 3.0}
    analysis: {bulk_exclusion: 3.0, target_relative_error: 0.02, msd_strain_window: [0.5, 1.5],
               drag_fit_heights: [10.0]}

  # ---------------------------------------------------------------------------------
  reference_mixtures:
    description: >
      The paper's second half at H = 25 in an 8 d box: its three mixture sweeps through the
      50:50 m_H = 3 mixture at 25 degrees (theta 22-28, m_H 1.5-3, f_T 0.25-0.75; figs 6-18),
      each mixture certified by a bracket of two starts on either side of the steady state
      (issue 34: targeted at the calibrated estimate +- 2 %, the powered stopping rule);
      c(phi) and the rheology from the reference scene. About one to two hours of both cores
      per mixture (python -m analysis.campaign estimate --figure-set): run across sessions
      with `python -m analysis.campaign pack` / `unpack` (packs/README.md), and published
      mixture by mixture into reference_mixtures/.
    box: {length_x: 8.0, length_z: 8.0}
    bin_width: 1.0
    seed: 2013
    contact: *paper_contact
    protocol:
      spinup_time: 20.0
      segment_time: 10.0
      steady_window: 6
      min_equilibration_time: 100.0
      max_equilibration_time: 3200.0
      production_time: 100.0
      n_blocks: 5
      sample_interval: 0.1
      msd_max_lag: 4.0
      msd_fit_start: 1.0
      msd_origin_interval: 1.0
    stability:
      normal_stiffness: [200000.0, 2000000.0]
      timestep_fraction: [0.04, 0.02]
      mass_ratios: [3.0]
      gas: {n_atoms: 100, packing_fraction: 0.3, speed: 10.0, collisions_per_particle: 200.0}
      chute: {height: 6.0, duration: 2.0}
    studies:
      mixture:
        height: 25.0
        certification: bracket
        # the four published mixtures ran with heavy_on_bottom_flowing / predicted_above
        # (shift 1 d) under the sign rule and keep it (adopt_from, cases.json); a mixture added
        # now starts targeted at the estimate +- 2 % under the powered rule (issue 34,
        # reference_mixtures/measurements/bracket_validation/), its estimate corrected by the
        # certified ones
        bracket:
          starts: [targeted_over, targeted_under]
          rule: power
          target_offset: 0.02
          target_from:
            - reference_mixtures/mixture/theta25_mH3_fT0.5/fields.nc
            - reference_mixtures/mixture/theta28_mH3_fT0.5/fields.nc
            - reference_mixtures/mixture/theta25_mH3_fT0.25/fields.nc
            - reference_mixtures/mixture/theta25_mH2_fT0.5/fields.nc
          # the misses on a line along m_H (m_H 3: 0.997-1.001, m_H 2: 1.005): m_H 1.5 at
          # 1.008 (estimate 0.6965 against 0.6904 from the m_H 3 mean); at m_H 3 the line
          # gives the m_H 3 points' mean
          target_along: mass_ratio
          # a pair that could not straddle (missing start named by the powered test) is
          # recorded here by `python -m analysis.campaign retarget`; its case aims anew
          retarget_from: reference_mixtures/retarget
        # the paper's three sweeps through 25/3/0.5 (figs 6-17; issue 35). The published
        # mixtures are adopted (adopt_from, cases.json); each other one is about one
        # relaxation time with the new protocol (python -m analysis.campaign estimate
        # --scene reference_mixtures): run them one at a time, packed between sessions
        # (packs/README.md), e.g. snakemake --cores 2 --config scene=reference_mixtures
        # results/reference_mixtures/mixture/theta24_mH3_fT0.5/fields.nc; the analysis of
        # those finished so far, to publish them: --config finished_only=true. m_H 2 (published
        # not certified, under the old protocol) reruns with rerun_published:
        # [theta25_mH2_fT0.5] under the scene; publish only once the rerun has finished.
        # A run stopped (packed) before its cap, or a bracket that ended at its cap without
        # a verdict (it keeps its checkpoint at the cap), continues past it with
        # extend_equilibration: {<case>: <time>} under the scene (docs/methods.md)
        sweeps:
          - {theta_deg: [22.0, 24.0, 25.0, 26.0, 28.0], mass_ratio: [3.0], heavy_fraction: [0.5]}
          - {theta_deg: [25.0], mass_ratio: [1.5, 2.0, 3.0], heavy_fraction: [0.5]}
          - {theta_deg: [25.0], mass_ratio: [3.0], heavy_fraction: [0.25, 0.5, 0.75]}
    drag_from: reference/fits/drag.nc
    # the published mixtures are finished outputs, in a fresh clone too (cases.json)
    adopt_from: reference_mixtures
    # theta 22 deg (issue 35): its targeted pair could not straddle (the start below sat at
    # the steady state from t ~ 600) and a new pair would need ~1900 (d/g)^0.5 more per
    # start, past the 5 h budget: it ran with end_equilibration: {theta22_mH3_fT0.5: 1050.0}
    # and is published not certified (its record keeps that cap); its checkpoint at t = 1050
    # is in the pack: rerun_published: [theta22_mH3_fT0.5] continues it under the scene's cap
    # issue 33: the mixtures published before the flow series (v_x, gamma-dot, phi per
    # segment) rerun one at a time under the current protocol, for correlated errors:
    # name the one running in rerun_published (packs/README.md: 26 and 28 deg are packed
    # part-way); publish only once every case named there has finished, for a publish
    # leaves out a named case that has not (its published record is not adopted)
    # the predictor a second time with this DEM's rheology (reference/fits/rheology.json) and
    # the boundary layers of the reference's H = 20 base flow at each mixture's theta
    rheology_from: reference/fits/rheology.json
    boundary_layers_from: reference/base
    # the mixtures published before the flow series were recorded (24, 25/3/0.5, 25/3/0.25,
    # 28 deg) take their v_x, gamma-dot and phi errors from the segment series of a rerun of
    # the same case, where one has been written out (python -m analysis.campaign flow-series)
    flow_series_from: reference_mixtures/flow_series
    continuum: {b: 0.041, c: 3.0}
    analysis: {bulk_exclusion: 3.0, target_relative_error: 0.02, msd_strain_window: [0.5, 1.5]}

  bracket_validation:
    description: >
      The validation run of the targeted bracket (issue 34): the canonical H = 25 mixture
      (25 deg, m_H 3, f_T 0.5, 8 d box) of reference_mixtures, its two starts placed at the
      estimated steady Delta y / y-bar plus and minus 2 % (the calibrated predictor corrected
      by its miss on the two other certified m_H 3 mixtures, never the canonical result
      itself), certified by the powered stopping rule. One run, about 1 h 15 of both cores.
    box: {length_x: 8.0, length_z: 8.0}
    bin_width: 1.0
    seed: 2013
    contact: *paper_contact
    protocol:
      spinup_time: 20.0
      segment_time: 10.0
      steady_window: 6
      min_equilibration_time: 100.0
      max_equilibration_time: 1500.0
      production_time: 100.0
      n_blocks: 5
      sample_interval: 0.1
      msd_max_lag: 4.0
      msd_fit_start: 1.0
      msd_origin_interval: 1.0
    stability:
      normal_stiffness: [200000.0, 2000000.0]
      timestep_fraction: [0.04, 0.02]
      mass_ratios: [3.0]
      gas: {n_atoms: 100, packing_fraction: 0.3, speed: 10.0, collisions_per_particle: 200.0}
      chute: {height: 6.0, duration: 2.0}
    studies:
      mixture:
        height: 25.0
        certification: bracket
        bracket:
          starts: [targeted_over, targeted_under]
          rule: power
          # 2 %: the drift test needs each start to move by ~0.06 d (2 errors) while the
          # pair closes; a first run at 1 % landed both starts ~0.3 % above their targets
          # (the layer's response to the new masses) and its under start sat near the steady
          # state from t = 40 to 320 (d/g)^0.5 (reference_mixtures/measurements/bracket_validation/README.md)
          target_offset: 0.02
          # the predictor's miss measured on certified mixtures other than this one
          target_from:
            - reference_mixtures/mixture/theta28_mH3_fT0.5/fields.nc
            - reference_mixtures/mixture/theta25_mH3_fT0.25/fields.nc
        sweeps:
          - {theta_deg: [25.0], mass_ratio: [3.0], heavy_fraction: [0.5]}
    drag_from: reference/fits/drag.nc
    # the predictor a second time with this DEM's rheology (reference/fits/rheology.json) and
    # the boundary layers of the reference's H = 20 base flow at 25 degrees
    rheology_from: reference/fits/rheology.json
    boundary_layers_from: reference/base
    continuum: {b: 0.041, c: 3.0}
    analysis: {bulk_exclusion: 3.0, target_relative_error: 0.02, msd_strain_window: [0.5, 1.5]}

  # ---------------------------------------------------------------------------------
  paper:
    description: The paper's full set-up (20d x 20d, H = 20/25) and sweep. Days on 2 cores.
    box: {length_x: 20.0, length_z: 20.0}
    bin_width: 1.0
    seed: 2013
    contact: *paper_contact
    protocol:
      spinup_time: 50.0
      segment_time: 25.0
      steady_window: 8
      min_equilibration_time: 200.0
      max_equilibration_time: 5000.0
      production_time: 1000.0
      n_blocks: 10
      sample_interval: 0.1
      msd_max_lag: 5.0
      msd_fit_start: 1.0
      msd_origin_interval: 1.0
    stability:
      normal_stiffness: [200000.0, 2000000.0, 20000000.0]
      timestep_fraction: [0.04, 0.02, 0.01]
      mass_ratios: [3.0, 20.0, 50.0]
      gas: {n_atoms: 100, packing_fraction: 0.3, speed: 10.0, collisions_per_particle: 1000.0}
      chute: {height: 6.0, duration: 2.0}
    studies:
      base:
        height: 20.0
        sweeps:
          - {theta_deg: [22.0, 23.0, 24.0, 25.0, 26.0, 27.0, 28.0, 29.0]}
          - {theta_deg: [25.0], friction: [1.0, 2.0]}
      mixture:
        height: 25.0
        # the paper's heavy-on-top start, certified against a heavy-on-bottom start
        certification: bracket
        bracket: {starts: [heavy_on_top, heavy_on_bottom]}
        sweeps:
          - {theta_deg: [22.0, 23.0, 24.0, 25.0, 26.0, 27.0, 28.0, 29.0], mass_ratio: [3.0], heavy_fraction: [0.5]}
          - {theta_deg: [25.0], mass_ratio: [1.5, 2.0, 3.0], heavy_fraction: [0.5]}
          - {theta_deg: [25.0], mass_ratio: [3.0], heavy_fraction: [0.25, 0.5, 0.75]}
      tracer:
        runs: 4
        sweeps:
          - {theta_deg: [22.0, 23.0, 24.0, 25.0, 26.0, 27.0, 28.0, 29.0], mass_ratio: [2.0, 5.0, 10.0, 20.0], tracer_height: [6.0, 10.0, 14.0, 18.0]}
    continuum: {b: 0.041, c: 3.0}
    analysis: {bulk_exclusion: 3.0, target_relative_error: 0.02}

  # ---------------------------------------------------------------------------------
  extreme:
    description: >
      Extreme cases through the normal pipeline: tracers and mixtures with m_H = 20 and 50,
      f_T = 0.05 and 0.95, a near-jamming 21 degree and a steep 32 degree chute. Each case
      ends with steady fields or a flag (jammed / accelerating / not_converged); flagged
      cases are shown in the report and kept out of the fits. About half an hour on 2 cores.
    box: {length_x: 8.0, length_z: 8.0}
    bin_width: 1.0
    seed: 2013
    contact: *paper_contact
    protocol:
      spinup_time: 10.0
      segment_time: 5.0
      steady_window: 6
      min_equilibration_time: 30.0
      max_equilibration_time: 150.0
      production_time: 50.0
      n_blocks: 5
      sample_interval: 0.1
      msd_max_lag: 2.0
      msd_fit_start: 0.5
      msd_origin_interval: 0.5
    studies:
      base:
        height: 10.0
        sweeps:
          - {theta_deg: [21.0, 25.0, 32.0]}
      mixture:
        height: 12.0
        initial_arrangement: mixed
        sweeps:
          - {theta_deg: [25.0], mass_ratio: [20.0, 50.0], heavy_fraction: [0.5]}
          - {theta_deg: [25.0], mass_ratio: [3.0], heavy_fraction: [0.05, 0.95]}
          - {theta_deg: [21.0, 32.0], mass_ratio: [3.0], heavy_fraction: [0.5]}
      tracer:
        runs: 4
        sweeps:
          - {theta_deg: [25.0], mass_ratio: [20.0, 50.0], tracer_height: [5.0]}
    continuum: {b: 0.041, c: 3.0}

  # ---------------------------------------------------------------------------------
  test:
    description: Tiny scene for CI and the end-to-end test; exercises every rule in ~1 minute.
    box: {length_x: 6.0, length_z: 6.0}
    bin_width: 1.0
    seed: 7
    contact: *paper_contact
    protocol:
      spinup_time: 2.0
      segment_time: 1.0
      steady_window: 4
      min_equilibration_time: 4.0
      max_equilibration_time: 6.0
      production_time: 4.0
      n_blocks: 2
      sample_interval: 0.1
      msd_max_lag: 1.0
      msd_fit_start: 0.3
      msd_origin_interval: 0.5
    stability:
      normal_stiffness: [200000.0, 2000000.0]
      timestep_fraction: [0.04, 0.02]
      mass_ratios: [3.0]
      gas: {n_atoms: 50, packing_fraction: 0.3, speed: 10.0, collisions_per_particle: 50.0}
      chute: {height: 4.0, duration: 0.2}
    studies:
      base:
        height: 6.0
        sweeps:
          - {theta_deg: [25.0]}
      mixture:
        height: 8.0
        # exercises the bracket and the flowing warm start (continuum b and c below)
        certification: bracket
        sweeps:
          - {theta_deg: [25.0], mass_ratio: [3.0], heavy_fraction: [0.5]}
      tracer:
        runs: 2
        per_run: 1
        discard_time: 0.5
        record_time: 0.5
        separation_time: 0.5
        sweeps:
          - {theta_deg: [25.0], mass_ratio: [5.0], tracer_height: [3.0]}
    # the predictor a second time with this DEM's rheology (reference/fits/rheology.json)
    rheology_from: reference/fits/rheology.json
    continuum: {b: 0.041, c: 3.0}
    # 6-8 d layers: 1 d of bulk exclusion
    analysis: {bulk_exclusion: 1.0, target_relative_error: 0.02}
