# The rough base (§2): one random close packing per box size and seed, cached in resources/.


rule base_packing:
    output:
        base="resources/base/base_Lx{length_x}_Lz{length_z}_t{thickness}_seed{seed}.npz",
    log:
        "resources/logs/base_packing/base_Lx{length_x}_Lz{length_z}_t{thickness}_seed{seed}.log",
    benchmark:
        "resources/benchmarks/base_packing/base_Lx{length_x}_Lz{length_z}_t{thickness}_seed{seed}.tsv"
    params:
        length_x=lambda w: float(w.length_x),
        length_z=lambda w: float(w.length_z),
        thickness=lambda w: float(w.thickness),
        seed=lambda w: int(w.seed),
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=1000,
        runtime=30,
    script:
        "../scripts/make_base.py"
