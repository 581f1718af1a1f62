# Oscillatory shear of one network: 5 variants x 2 amplitudes x 3 directions
# x 3 seeds = 90 runs; the amplitude sweep reuses the same rule.

rule shear:
    input:
        network=OUT + "/networks/seed{seed}.nc",
    output:
        RUN,
    params:
        ei=shear_ei,
        cycles=config["shear"]["cycles"],
        dt=config["shear"]["dt"],
        samples=config["shear"].get("samples_per_cycle", 100),
        kc=config["shear"].get("crosslink_stiffness", 800.0),
        mobility=config["shear"].get("mobility", "sbt"),
        sterics=steric_args(),
        scheme=config["shear"].get("link_scheme", "implicit"),
        time_scheme=config["shear"].get("time_scheme", "backward_euler"),
        theta=config["shear"].get("theta", 0.5),
    log:
        f"{LOGS}/runs/{{variant}}/gamma{{amplitude}}/{{direction}}/seed{{seed}}.log",
    benchmark:
        f"{BENCH}/runs/{{variant}}/gamma{{amplitude}}/{{direction}}/seed{{seed}}.tsv"
    threads: threads_for("shear")
    resources:
        runtime=resources_for("shear", "runtime", 1440),
        mem_mb=resources_for("shear", "mem_mb", 4000),
    shell:
        "export NUMBA_NUM_THREADS={threads}; "
        "fibrenet shear {input.network} --out {output} --ei {params.ei} "
        "--amplitude {wildcards.amplitude} --direction {wildcards.direction} "
        "--cycles {params.cycles} --dt {params.dt} "
        "--samples-per-cycle {params.samples} --crosslink-stiffness {params.kc} "
        "--mobility {params.mobility} {params.sterics} --link-scheme {params.scheme} "
        "--time-scheme {params.time_scheme} --theta {params.theta} "
        "--variant {wildcards.variant} > {log} 2>&1"
