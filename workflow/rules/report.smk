# Figures and tables of the report (snakemake --report results/<scene>/report.html): analogues
# of the paper's figures 3-17 and tables 3-4, error against run time, and the headline table.
# Captions are in workflow/report/.

#: the mixture sweeps as configured: the figures group the cases by them
MIXTURE_SWEEPS = SCENE["studies"].get("mixture", {}).get("sweeps", [])
CATEGORY = {
    "headline": "1. Headline: paper against measured",
    "base": "2. Base flow and buoyancy (section 4.1)",
    "drag": "3. Tracer drag (section 4.1)",
    "mixture": "4. Mixtures and segregation (section 4.2)",
    "prediction": "5. Predictor against DEM (section 4.3)",
    "error_against_run_time": "6. Error against run time",
}

# Labels of every report item (the report's result tables can be filtered by them): the
# paper's figure or table it is an analogue of, what it shows, the sweep it runs over.
LABELS = {
    "headline": {"paper": "all", "shows": "paper against measured", "sweep": "-", "kind": "table"},
    "case_status": {"paper": "-", "shows": "DEM cases, steady state", "sweep": "-", "kind": "table"},
    "fig03_base_flow": {"paper": "fig 03", "shows": "base-flow profiles", "sweep": "theta", "kind": "figure"},
    "tables3_4_buoyancy": {"paper": "tables 3-4", "shows": "buoyancy", "sweep": "theta, mu_p", "kind": "figure"},
    "tables3_4_buoyancy_html": {"paper": "tables 3-4", "shows": "buoyancy", "sweep": "theta, mu_p", "kind": "table"},
    "rheology": {"paper": "table 2", "shows": "mu(I), phi(I) of this DEM against table 2", "sweep": "theta", "kind": "figure"},
    "fig04_drag": {"paper": "fig 04", "shows": "tracer drag", "sweep": "theta", "kind": "figure"},
    "fig05_drag_coefficient": {"paper": "fig 05", "shows": "drag coefficient c", "sweep": "phi", "kind": "figure"},
    "fig06_mixture_profiles": {"paper": "fig 06", "shows": "mixture profiles", "sweep": "theta", "kind": "figure"},
    "fig07_mean_square_displacement": {"paper": "fig 07", "shows": "mean square displacement", "sweep": "-", "kind": "figure"},
    "fig08_diffusivity_profiles": {"paper": "fig 08", "shows": "diffusivity", "sweep": "theta", "kind": "figure"},
    "fig09_effective_temperature_inclination": {"paper": "fig 09", "shows": "effective temperature", "sweep": "theta", "kind": "figure"},
    "fig10_mass_ratio_profiles": {"paper": "fig 10", "shows": "mixture profiles", "sweep": "m_H", "kind": "figure"},
    "fig11_effective_temperature_mass_ratio": {"paper": "fig 11", "shows": "effective temperature", "sweep": "m_H", "kind": "figure"},
    "fig12_diffusivity_shear_rate": {"paper": "fig 12", "shows": "diffusivity against shear rate", "sweep": "all", "kind": "figure"},
    "fig13_segregation_check_inclination": {"paper": "fig 13", "shows": "segregation check", "sweep": "theta", "kind": "figure"},
    "fig14_segregation_check_mass_ratio": {"paper": "fig 14", "shows": "segregation check", "sweep": "m_H", "kind": "figure"},
    "fig15_prediction_inclination": {"paper": "fig 15", "shows": "predictor against DEM", "sweep": "theta", "kind": "figure"},
    "fig16_prediction_mass_ratio": {"paper": "fig 16", "shows": "predictor against DEM", "sweep": "m_H", "kind": "figure"},
    "fig17_prediction_heavy_fraction": {"paper": "fig 17", "shows": "predictor against DEM", "sweep": "f_T", "kind": "figure"},
    "mixture_layers": {"paper": "-", "shows": "final configuration of each mixture, side view", "sweep": "-", "kind": "figure"},
    "fig18_segregation_transient": {"paper": "section 4.2", "shows": "approach to segregation, DEM against eq. 3.21", "sweep": "-", "kind": "figure"},
    "error_against_simulated_time": {"paper": "-", "shows": "field errors against run time", "sweep": "-", "kind": "figure"},
    "error_against_wall_time": {"paper": "-", "shows": "b, c errors against wall time", "sweep": "-", "kind": "figure"},
    "error_against_wall_time_scenes": {"paper": "-", "shows": "scenes compared", "sweep": "-", "kind": "figure"},
}


rule headline_table:
    """The paper's numbers beside the measured ones with a verdict; the case status table."""
    input:
        unpack(headline_inputs),
    output:
        headline=report(f"{FIGURES}/headline.html", caption="../report/headline.rst",
                        category=CATEGORY["headline"], labels=LABELS["headline"]),
        cases=report(f"{FIGURES}/case_status.html", caption="../report/case_status.rst",
                     category=CATEGORY["headline"], labels=LABELS["case_status"]),
        rows=f"{FITS}/headline.json",
    log:
        f"{RESULTS}/logs/report/headline.log",
    benchmark:
        f"{RESULTS}/benchmarks/report/headline.tsv"
    params:
        scene=SCENE_NAME,
        analysis=ANALYSIS["headline"],
        sweeps=MIXTURE_SWEEPS,
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=1000,
        runtime=10,
    script:
        "../scripts/headline_table.py"


rule plot_base_flow:
    """Fig 3 (base-flow profiles per inclination) and tables 3-4 (buoyancy)."""
    input:
        fields=fields_files("base"),
        buoyancy=f"{FITS}/buoyancy.nc",
    output:
        profiles=report(f"{FIGURES}/fig03_base_flow.png", caption="../report/fig03_base_flow.rst",
                        category=CATEGORY["base"], labels=LABELS["fig03_base_flow"]),
        buoyancy=report(f"{FIGURES}/tables3_4_buoyancy.png", caption="../report/tables3_4_buoyancy.rst",
                        category=CATEGORY["base"], labels=LABELS["tables3_4_buoyancy"]),
        tables=report(f"{FIGURES}/tables3_4_buoyancy.html", caption="../report/tables3_4_buoyancy.rst",
                      category=CATEGORY["base"], labels=LABELS["tables3_4_buoyancy_html"]),
    log:
        f"{RESULTS}/logs/report/base_flow.log",
    benchmark:
        f"{RESULTS}/benchmarks/report/base_flow.tsv"
    params:
        surface_ratio=_ANALYSIS.surface_ratio,
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=1000,
        runtime=10,
    script:
        "../scripts/plot_base_flow.py"


rule plot_rheology:
    """mu and phi against I: this DEM's base flows, the fitted law and table 2."""
    input:
        fit=f"{FITS}/rheology.json",
    output:
        figure=report(f"{FIGURES}/rheology.png", caption="../report/rheology.rst",
                      category=CATEGORY["base"], labels=LABELS["rheology"]),
    log:
        f"{RESULTS}/logs/report/rheology.log",
    benchmark:
        f"{RESULTS}/benchmarks/report/rheology.tsv"
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=1000,
        runtime=10,
    script:
        "../scripts/plot_rheology.py"


rule plot_drag:
    """Figs 4-5: drag force against eta v per inclination; c against phi."""
    input:
        drag=f"{FITS}/drag.nc",
        coefficients=f"{FITS}/coefficients.json",
    output:
        drag=report(f"{FIGURES}/fig04_drag.png", caption="../report/fig04_drag.rst",
                    category=CATEGORY["drag"], labels=LABELS["fig04_drag"]),
        coefficient=report(f"{FIGURES}/fig05_drag_coefficient.png",
                           caption="../report/fig05_drag_coefficient.rst", category=CATEGORY["drag"],
                           labels=LABELS["fig05_drag_coefficient"]),
    log:
        f"{RESULTS}/logs/report/drag.log",
    benchmark:
        f"{RESULTS}/benchmarks/report/drag.tsv"
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=1000,
        runtime=10,
    script:
        "../scripts/plot_drag.py"


rule plot_mixtures:
    """Figs 6-14: mixture profiles, MSD, diffusivity, effective temperature, segregation check."""
    input:
        fields=fields_files("mixture"),
        diffusivity=f"{FITS}/diffusivity.nc",
        temperature=f"{FITS}/effective_temperature.nc",
        segregation=f"{FITS}/segregation_check.nc",
    output:
        **{
            name: report(f"{FIGURES}/{name}.png", caption=f"../report/{name}.rst",
                         category=CATEGORY["mixture"], labels=LABELS[name])
            for name in MIXTURE_FIGURES
        },
    log:
        f"{RESULTS}/logs/report/mixtures.log",
    benchmark:
        f"{RESULTS}/benchmarks/report/mixtures.tsv"
    params:
        sweeps=MIXTURE_SWEEPS,
        surface_ratio=_ANALYSIS.surface_ratio,
        msd_strain_window=_ANALYSIS.msd_strain_window,
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=1000,
        runtime=10,
    script:
        "../scripts/plot_mixtures.py"


rule draw_layers:
    """Each mixture's final configuration: a side view in the report, an OVITO file per case."""
    input:
        fields=fields_files("mixture"),
    output:
        figure=report(f"{FIGURES}/mixture_layers.png", caption="../report/mixture_layers.rst",
                      category=CATEGORY["mixture"], labels=LABELS["mixture_layers"]),
        layers=directory(f"{RESULTS}/layers"),
    log:
        f"{RESULTS}/logs/report/layers.log",
    benchmark:
        f"{RESULTS}/benchmarks/report/layers.tsv"
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=1000,
        runtime=10,
    script:
        "../scripts/draw_layers.py"


rule plot_prediction:
    """Figs 15-17: predictor (lines) against DEM (symbols) for the three sweeps."""
    input:
        fields=fields_files("mixture"),
        predictions=prediction_files(),
        comparisons=comparison_files(),
        calibrated=calibrated_files("prediction"),
    output:
        **{
            name: report(f"{FIGURES}/{name}.png", caption=f"../report/{name}.rst",
                         category=CATEGORY["prediction"], labels=LABELS[name])
            for name in PREDICTION_FIGURES
        },
    log:
        f"{RESULTS}/logs/report/prediction.log",
    benchmark:
        f"{RESULTS}/benchmarks/report/prediction.tsv"
    params:
        sweeps=MIXTURE_SWEEPS,
        surface_ratio=_ANALYSIS.surface_ratio,
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=1000,
        runtime=10,
    script:
        "../scripts/plot_prediction.py"


rule plot_transient:
    """The approach to the segregated state: DEM against the time-dependent model (eq. 3.21)."""
    input:
        fields=fields_files("mixture"),
        coefficients=f"{FITS}/coefficients.json",
    output:
        table=f"{FITS}/transient.nc",
        figure=report(f"{FIGURES}/fig18_segregation_transient.png",
                      caption="../report/fig18_segregation_transient.rst",
                      category=CATEGORY["prediction"], labels=LABELS["fig18_segregation_transient"]),
    log:
        f"{RESULTS}/logs/report/transient.log",
    benchmark:
        f"{RESULTS}/benchmarks/report/transient.tsv"
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=1000,
        runtime=10,
    script:
        "../scripts/plot_transient.py"


rule plot_error_against_run_time:
    """Errors of the fields, b, c and f against run time; scenes compared."""
    input:
        error_against_run_time=f"{FITS}/error_against_run_time.nc",
        other_scenes=other_scene_error_against_run_time,
    output:
        fields=report(f"{FIGURES}/error_against_simulated_time.png",
                      caption="../report/error_against_simulated_time.rst",
                      category=CATEGORY["error_against_run_time"], labels=LABELS["error_against_simulated_time"]),
        fits=report(f"{FIGURES}/error_against_wall_time.png",
                    caption="../report/error_against_wall_time.rst", category=CATEGORY["error_against_run_time"],
                    labels=LABELS["error_against_wall_time"]),
        scenes=report(f"{FIGURES}/error_against_wall_time_scenes.png",
                      caption="../report/error_against_wall_time_scenes.rst",
                      category=CATEGORY["error_against_run_time"], labels=LABELS["error_against_wall_time_scenes"]),
    log:
        f"{RESULTS}/logs/report/error_against_run_time.log",
    benchmark:
        f"{RESULTS}/benchmarks/report/error_against_run_time.tsv"
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=1000,
        runtime=10,
    script:
        "../scripts/plot_error_against_run_time.py"
