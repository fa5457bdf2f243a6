# Numerical stability of the contact model (stiffness x time step), run only by scenes with
# a `stability:` section.


rule stability_study:
    input:
        base=base_packing_file(),
    output:
        data=f"{RESULTS}/stability/stability.nc",
        table=f"{RESULTS}/stability/stability.csv",
        html=report(f"{RESULTS}/stability/stability.html", category="Numerical stability",
                    caption="../report/stability_table.rst",
                    labels={"paper": "section 2", "shows": "contact-model stability",
                            "sweep": "k_n, dt", "kind": "table"}),
        figure=report(f"{RESULTS}/stability/stability.png", category="Numerical stability",
                      caption="../report/stability.rst",
                      labels={"paper": "section 2", "shows": "contact-model stability",
                              "sweep": "k_n, dt", "kind": "figure"}),
    log:
        f"{RESULTS}/logs/stability/stability.log",
    benchmark:
        f"{RESULTS}/benchmarks/stability/stability.tsv"
    params:
        settings=SCENE.get("stability", {}),
        box_length=SCENE["box"]["length_x"],
        restitution=SCENE["contact"]["restitution"],
        default_stiffness=SCENE["contact"]["normal_stiffness"],
        default_fraction=SCENE["contact"]["timestep_fraction"],
    threads: 1
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=1000,
        runtime=60,
    script:
        "../scripts/stability_study.py"
