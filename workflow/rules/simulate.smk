# DEM cases (§2) through LAMMPS' Python module: one rule per study.


rule simulate_base:
    input:
        base=base_packing_file(),
    output:
        fields=f"{RESULTS}/base/{{case}}/fields.nc",
        restart=f"{RESULTS}/base/{{case}}/steady.restart",
    log:
        f"{RESULTS}/logs/base/{{case}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/base/{{case}}.tsv"
    params:
        scene=SCENE,
        case=case_spec("base"),
        lammps_log=lambda w: f"{RESULTS}/logs/base/{w.case}.lammps.log",
        # not an output: Snakemake keeps it when a job fails, so a rerun resumes from it
        checkpoint_dir=lambda w: f"{RESULTS}/checkpoints/base/{w.case}",
        checkpoint_seconds=SCENE.get("checkpoint_seconds", 300.0),
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=2000,
        runtime=24 * 60,
    script:
        "../scripts/simulate_case.py"


rule simulate_mixture:
    input:
        base=base_packing_file(),
    output:
        fields=f"{RESULTS}/mixture/{{case}}/fields.nc",
    log:
        f"{RESULTS}/logs/mixture/{{case}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/mixture/{{case}}.tsv"
    params:
        scene=SCENE,
        case=case_spec("mixture"),
        lammps_log=lambda w: f"{RESULTS}/logs/mixture/{w.case}.lammps.log",
        # not an output: Snakemake keeps it when a job fails, so a rerun resumes from it
        checkpoint_dir=lambda w: f"{RESULTS}/checkpoints/mixture/{w.case}",
        checkpoint_seconds=SCENE.get("checkpoint_seconds", 300.0),
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=2000,
        runtime=72 * 60,
    script:
        "../scripts/simulate_case.py"


rule simulate_tracer:
    input:
        base=base_packing_file(),
        restart=lambda w: f"{RESULTS}/base/{tracer_base_case(w)}/steady.restart",
        base_fields=lambda w: f"{RESULTS}/base/{tracer_base_case(w)}/fields.nc",
    output:
        fields=f"{RESULTS}/tracer/{{case}}/fields.nc",
        tracers=f"{RESULTS}/tracer/{{case}}/tracers.nc",
    log:
        f"{RESULTS}/logs/tracer/{{case}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/tracer/{{case}}.tsv"
    params:
        scene=SCENE,
        case=case_spec("tracer"),
        lammps_log=lambda w: f"{RESULTS}/logs/tracer/{w.case}.lammps.log",
        # not an output: Snakemake keeps it when a job fails, so a rerun resumes from it
        checkpoint_dir=lambda w: f"{RESULTS}/checkpoints/tracer/{w.case}",
        checkpoint_seconds=SCENE.get("checkpoint_seconds", 300.0),
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=2000,
        runtime=12 * 60,
    script:
        "../scripts/simulate_case.py"
