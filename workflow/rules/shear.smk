# Oscillatory shear of one network: 5 variants x 2 amplitudes x 3 directions
# x 3 seeds = 90 runs; the amplitude sweep reuses the same rule.

rule shear:
    input:
        network=OUT + "/networks/seed{seed}.nc",
    output:
        RUN,
    params:
        ei=shear_ei,
        options=shear_options(config["shear"]),
    log:
        f"{LOGS}/runs/{{variant}}/gamma{{amplitude}}/{{direction}}/seed{{seed}}.log",
    benchmark:
        f"{BENCH}/runs/{{variant}}/gamma{{amplitude}}/{{direction}}/seed{{seed}}.tsv"
    threads: threads_for("shear")
    resources:
        runtime=resources_for("shear", "runtime", 1440),
        mem_mb=resources_for("shear", "mem_mb", 4000),
    shell:
        SHEAR_SHELL
