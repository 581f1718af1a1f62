# Frequency sweep (config key `frequency_sweep`, target `frequency_sweep`): one
# variant, seed and flow direction sheared at several frequencies f and strain
# amplitudes on the matrix's network of that seed. Each run takes the config's
# `shear` settings with the sweep's cycles and dt = 1/(f * steps_per_cycle), so
# every frequency is resolved by the same number of steps per cycle (time is
# in units of 1/f_ref). `fibrenet frequency` analyses each run on its own time
# axis into one dataset (frequency, amplitude); `figure_frequency` draws it.

FREQ = config.get("frequency_sweep") or {}
FREQ_OUT = f"{OUT}/frequency"
FREQ_RUN = FREQ_OUT + "/{variant}/f{frequency}/gamma{amplitude}/{direction}/seed{seed}.nc"
FREQ_FREQUENCIES = [str(float(f)) for f in FREQ.get("frequencies", [])]  # "0.1", "1.0"
FREQ_AMPLITUDES = [str(float(a)) for a in FREQ.get("amplitudes", [])]

# What the schema cannot express, checked here so that `snakemake -n` refuses
# the config at once: the variant must be one of the config's, and the time
# step 1/(f * steps_per_cycle) must divide the sampling interval
# 1/(f * samples_per_cycle), i.e. samples_per_cycle must divide steps_per_cycle.
if FREQ:
    if FREQ["variant"] not in config["variants"]:
        raise ValueError(
            f"config key 'frequency_sweep.variant': {FREQ['variant']!r} is not one of "
            f"the variants {VARIANTS}"
        )
    _spc = int(config["shear"].get("samples_per_cycle", 100))
    if int(FREQ["steps_per_cycle"]) % _spc:
        raise ValueError(
            f"config key 'frequency_sweep.steps_per_cycle': {FREQ['steps_per_cycle']} is "
            f"not a multiple of shear.samples_per_cycle = {_spc}, so dt = "
            f"1/(f * steps_per_cycle) does not divide the sampling interval "
            f"1/(f * samples_per_cycle)"
        )
    if int(FREQ.get("analysed_cycles", 3)) > float(FREQ["cycles"]):
        raise ValueError(
            f"config key 'frequency_sweep.analysed_cycles': {FREQ.get('analysed_cycles', 3)} "
            f"exceeds frequency_sweep.cycles = {FREQ['cycles']}"
        )

FREQ_RUNS = expand(
    FREQ_RUN,
    variant=FREQ.get("variant", []),
    frequency=FREQ_FREQUENCIES,
    amplitude=FREQ_AMPLITUDES,
    direction=FREQ.get("direction", []),
    seed=FREQ.get("seed", []),
)


wildcard_constraints:
    frequency=r"[0-9]+(\.[0-9]+)?(e-?[0-9]+)?",


def frequency_dt(frequency):
    """The sweep's time step at frequency f: 1/(f * steps_per_cycle)."""
    return 1.0 / (float(frequency) * int(FREQ["steps_per_cycle"]))


def frequency_shear_options(wildcards):
    """`fibrenet shear` options of one sweep run (the config's `shear` with the
    sweep's cycles and dt, the fallback time steps scaled with it), and its
    frequency."""
    dt = frequency_dt(wildcards.frequency)
    # the fallback steps keep their ratios to the matrix's dt
    base = float(config["shear"]["dt"])
    fallback = [dt * float(d) / base for d in config["shear"].get("fallback_dt", [])]
    sh = {**config["shear"], "cycles": FREQ["cycles"], "dt": dt, "fallback_dt": fallback}
    return f"{shear_options(sh)} --frequency {wildcards.frequency}"


rule frequency_shear:
    input:
        network=OUT + "/networks/seed{seed}.nc",
    output:
        FREQ_RUN,
    params:
        ei=shear_ei,
        options=frequency_shear_options,
    log:
        f"{LOGS}/frequency/{{variant}}/f{{frequency}}/gamma{{amplitude}}/{{direction}}/seed{{seed}}.log",
    benchmark:
        f"{BENCH}/frequency/{{variant}}/f{{frequency}}/gamma{{amplitude}}/{{direction}}/seed{{seed}}.tsv"
    threads: threads_for("shear")
    resources:
        runtime=resources_for("shear", "runtime", 1440),
        mem_mb=resources_for("shear", "mem_mb", 4000),
    shell:
        SHEAR_SHELL


rule frequency_analyse:
    input:
        runs=FREQ_RUNS,
        code=source_files("analysis/frequency.py", "analysis/rheology.py", "analysis/series.py",
                          "units.py"),
    output:
        f"{FREQ_OUT}/frequency.nc",
    params:
        cycles=FREQ.get("analysed_cycles", 3),
    log:
        f"{LOGS}/frequency/analyse.log",
    benchmark:
        f"{BENCH}/frequency/analyse.tsv"
    threads: threads_for("analyse")
    resources:
        runtime=resources_for("analyse", "runtime", 30),
        mem_mb=resources_for("analyse", "mem_mb", 8000),
    shell:
        "export NUMBA_NUM_THREADS={threads}; "
        "fibrenet frequency {input.runs} --cycles {params.cycles} --out {output} "
        "> {log} 2>&1"


rule figure_frequency:
    input:
        sweep=f"{FREQ_OUT}/frequency.nc",
        module=figure_module("frequency"),
    output:
        png=report(
            f"{OUT}/figures/figfrequency.png",
            caption="../report/figfrequency.rst",
            category="Figures",
        ),
        pdf=f"{OUT}/figures/figfrequency.pdf",
    log:
        f"{LOGS}/figures/figfrequency.log",
    benchmark:
        f"{BENCH}/figures/figfrequency.tsv"
    threads: threads_for("figure")
    resources:
        runtime=resources_for("figure", "runtime", 15),
        mem_mb=resources_for("figure", "mem_mb", 4000),
    shell:
        "export NUMBA_NUM_THREADS={threads}; "
        "(fibrenet frequency-figure {input.sweep} --out {output.png} && "
        "fibrenet frequency-figure {input.sweep} --out {output.pdf}) > {log} 2>&1"


rule frequency_sweep:
    """The frequency sweep's runs, its dataset and its figure."""
    input:
        f"{FREQ_OUT}/frequency.nc",
        expand(f"{OUT}/figures/figfrequency.{{ext}}", ext=["png", "pdf"]),
