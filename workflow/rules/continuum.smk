# Continuum predictor (§3.3, §4.3) for every DEM mixture case, with the fitted b and c(phi)
# of coefficients.json, and its comparison with the DEM fields (figs 15-17).


rule predict_continuum:
    input:
        fields=f"{RESULTS}/mixture/{{case}}/fields.nc",
        coefficients=f"{RESULTS}/fits/coefficients.json",
    output:
        prediction=f"{RESULTS}/continuum/{{case}}/prediction.nc",
        comparison=f"{RESULTS}/continuum/{{case}}/comparison.nc",
    log:
        f"{RESULTS}/logs/continuum/{{case}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/continuum/{{case}}.tsv"
    params:
        case=lambda w: w.case,
        theta_deg=lambda w: CASES["mixture"][w.case].theta_deg,
        mass_ratio=lambda w: CASES["mixture"][w.case].mass_ratio,
        heavy_fraction=lambda w: CASES["mixture"][w.case].heavy_fraction,
        height=SCENE["studies"].get("mixture", {}).get("height", 25.0),
        analysis=ANALYSIS,
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=500,
        runtime=5,
    script:
        "../scripts/predict_case.py"
