# Fits of the model coefficients and the paper's analyses (§4.1-4.2): one rule per observable.
# Every output is a NetCDF (or JSON) file under results/<scene>/fits/.


rule fit_diffusivity:
    """b of D = b shear_rate (eq. 3.31, fig 12) from the bulk bins of every mixture and base case."""
    input:
        fields=fields_files("mixture", "base"),
    output:
        fit=f"{FITS}/diffusivity.nc",
    log:
        f"{RESULTS}/logs/fits/diffusivity.log",
    benchmark:
        f"{RESULTS}/benchmarks/fits/diffusivity.tsv"
    params:
        analysis=ANALYSIS["fit_diffusivity"],
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=1000,
        runtime=10,
    script:
        "../scripts/fit_diffusivity.py"


rule fit_drag:
    """c per inclination and c(phi) from the tracer cases (eq. 3.28, figs 4-5)."""
    input:
        tracers=tracer_files("tracers"),
        base_fields=tracer_files("base"),
        tracer_fields=tracer_files("fields"),
    output:
        fit=f"{FITS}/drag.nc",
    log:
        f"{RESULTS}/logs/fits/drag.log",
    benchmark:
        f"{RESULTS}/benchmarks/fits/drag.tsv"
    params:
        analysis=ANALYSIS["fit_drag"],
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=1000,
        runtime=10,
    script:
        "../scripts/fit_drag.py"


rule fit_rheology:
    """mu(I), phi(I) and a (eqs 3.33-3.38) from the bulk of the base flows; the mixtures compared."""
    input:
        fields=rheology_flows(),
        checks=fields_files("mixture"),
    output:
        fit=f"{FITS}/rheology.json",
    log:
        f"{RESULTS}/logs/fits/rheology.log",
    benchmark:
        f"{RESULTS}/benchmarks/fits/rheology.tsv"
    params:
        analysis=ANALYSIS["fit_rheology"],
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=1000,
        runtime=10,
    script:
        "../scripts/fit_rheology.py"


rule coefficients:
    """coefficients.json: fitted b and c(phi), or the configured values where the scene has no fit."""
    input:
        **fit_files(),
    output:
        coefficients=f"{FITS}/coefficients.json",
    log:
        f"{RESULTS}/logs/fits/coefficients.log",
    benchmark:
        f"{RESULTS}/benchmarks/fits/coefficients.tsv"
    params:
        scene=SCENE_NAME,
        # the other scene's drag fit c comes from, named as the input is (a function: the
        # linter reads a plain string that prefixes an input as a hard-coded path)
        drag_from=lambda w, input: None if HAS["tracer"] else input.get("drag"),
        analysis=ANALYSIS["coefficients"],
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=500,
        runtime=5,
    script:
        "../scripts/write_coefficients.py"


rule buoyancy:
    """F_b/cos(theta) and its normal and tangential parts per base case (tables 3-4)."""
    input:
        fields=fields_files("base"),
    output:
        buoyancy=f"{FITS}/buoyancy.nc",
    log:
        f"{RESULTS}/logs/fits/buoyancy.log",
    benchmark:
        f"{RESULTS}/benchmarks/fits/buoyancy.tsv"
    params:
        analysis=ANALYSIS["buoyancy"],
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=500,
        runtime=5,
    script:
        "../scripts/tabulate_buoyancy.py"


rule effective_temperature:
    """T_E = c pi eta D and T_K profiles of every mixture case (figs 9, 11)."""
    input:
        fields=fields_files("mixture"),
        coefficients=f"{FITS}/coefficients.json",
    output:
        temperature=f"{FITS}/effective_temperature.nc",
    log:
        f"{RESULTS}/logs/fits/effective_temperature.log",
    benchmark:
        f"{RESULTS}/benchmarks/fits/effective_temperature.tsv"
    params:
        analysis=ANALYSIS["effective_temperature"],
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=500,
        runtime=5,
    script:
        "../scripts/compute_effective_temperature.py"


rule segregation_check:
    """[f(1-f)]^-1 df/dy against 1/T_E with the theory slope -(m_H - 1) cos(theta) (figs 13-14)."""
    input:
        temperature=f"{FITS}/effective_temperature.nc",
    output:
        check=f"{FITS}/segregation_check.nc",
    log:
        f"{RESULTS}/logs/fits/segregation_check.log",
    benchmark:
        f"{RESULTS}/benchmarks/fits/segregation_check.tsv"
    params:
        analysis=ANALYSIS["segregation_check"],
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=500,
        runtime=5,
    script:
        "../scripts/check_segregation.py"


rule error_against_run_time:
    """Standard errors of the fields, b, c and the predictor-vs-DEM RMS of f against run time."""
    input:
        fields=fields_files("base", "mixture", "tracer"),
        tracers=tracer_files("tracers"),
        tracer_fields=tracer_files("fields"),
        tracer_base_fields=tracer_files("base"),
        comparisons=comparison_files(),
    output:
        error_against_run_time=f"{FITS}/error_against_run_time.nc",
    log:
        f"{RESULTS}/logs/fits/error_against_run_time.log",
    benchmark:
        f"{RESULTS}/benchmarks/fits/error_against_run_time.tsv"
    params:
        scene=SCENE_NAME,
        analysis=ANALYSIS["error_against_run_time"],
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=2000,
        runtime=30,
    script:
        "../scripts/error_against_run_time.py"
