# Continuum predictor (§3.3, table 5) for every DEM mixture case.


rule predict_continuum:
    input:
        fields=f"{RESULTS}/mixture/{{case}}/fields.nc",
    output:
        prediction=f"{RESULTS}/continuum/{{case}}/prediction.nc",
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
        b=SCENE.get("continuum", {}).get("b", 0.041),
        c=SCENE.get("continuum", {}).get("c", 3.0),
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=500,
        runtime=5,
    script:
        "../scripts/predict_case.py"
