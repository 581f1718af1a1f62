# One constructed network per seed, shared by all variants (docs/model.md section 11).
# The log holds the start and end times, the builder's own output and a
# summary of the network (fibres, links per fibre, subnetworks).


rule network:
    output:
        OUT + "/networks/seed{seed}.nc",
    params:
        command=network_command,
    log:
        f"{LOGS}/networks/seed{{seed}}.log",
    benchmark:
        f"{BENCH}/networks/seed{{seed}}.tsv"
    threads: threads_for("network")
    resources:
        runtime=resources_for("network", "runtime", 120),
        mem_mb=resources_for("network", "mem_mb", 2000),
    shell:
        NETWORK_SHELL
