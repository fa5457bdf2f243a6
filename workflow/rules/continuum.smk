# Continuum predictor (§3.3, §4.3) for every DEM mixture case, with the fitted b and c(phi)
# of coefficients.json, and its comparison with the DEM fields (figs 15-17): with the paper's
# table-2 rheology, and where the scene has a rheology fit (its own or rheology_from) with that.  The case's
# theta, m_H, f_T and nominal height are read from the DEM fields file, not from config.


rule predict_continuum:
    input:
        fields=f"{RESULTS}/mixture/{{case}}/fields.nc",
        coefficients=f"{RESULTS}/fits/coefficients.json",
        flow_series=lambda wildcards: flow_series_file(wildcards.case) or [],
    output:
        prediction=f"{RESULTS}/continuum/{{case}}/prediction.nc",
        comparison=f"{RESULTS}/continuum/{{case}}/comparison.nc",
    log:
        f"{RESULTS}/logs/continuum/{{case}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/continuum/{{case}}.tsv"
    params:
        analysis=ANALYSIS["predict_continuum"],
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=500,
        runtime=5,
    script:
        "../scripts/predict_case.py"


rule predict_continuum_calibrated:
    """The same predictor with this DEM's fitted rheology (fits/rheology.json) instead of table 2,
    and the boundary layers of a base flow at the case's theta (the scene's own, else those of
    boundary_layers_from; none without either)."""
    input:
        fields=f"{RESULTS}/mixture/{{case}}/fields.nc",
        coefficients=f"{RESULTS}/fits/coefficients.json",
        rheology=rheology_file() or [],
        boundary_flow=lambda wildcards: boundary_flow_file(wildcards.case) or [],
        flow_series=lambda wildcards: flow_series_file(wildcards.case) or [],
    output:
        prediction=f"{RESULTS}/continuum/{{case}}/prediction_calibrated.nc",
        comparison=f"{RESULTS}/continuum/{{case}}/comparison_calibrated.nc",
    log:
        f"{RESULTS}/logs/continuum/{{case}}_calibrated.log",
    benchmark:
        f"{RESULTS}/benchmarks/continuum/{{case}}_calibrated.tsv"
    params:
        analysis=ANALYSIS["predict_continuum"],
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=500,
        runtime=5,
    script:
        "../scripts/predict_case.py"
