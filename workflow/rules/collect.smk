# Stack the runs into one dataset (dims variant, amplitude, direction, seed,
# time) and analyse it (Fourier / LAOS metrics, docs/model.md section 10).
# Two run sets: the 90-run matrix under <results>/, the amplitude sweep under
# <results>/sweep/ (rules collect_sweep, analyse_sweep).

RUN_SETS = {
    "": (f"{OUT}/", MATRIX_RUNS),
    "_sweep": (f"{OUT}/sweep/", SWEEP_RUNS),
}

for _suffix, (_prefix, _runs) in RUN_SETS.items():

    rule:
        name:
            f"collect{_suffix}"
        input:
            runs=_runs,
            config=f"{OUT}/config.yaml",
        output:
            f"{_prefix}runs.nc",
        log:
            f"{LOGS}/collect{_suffix}.log",
        benchmark:
            f"{BENCH}/collect{_suffix}.tsv"
        threads: threads_for("collect")
        resources:
            runtime=resources_for("collect", "runtime", 30),
            mem_mb=resources_for("collect", "mem_mb", 8000),
        shell:
            "export NUMBA_NUM_THREADS={threads}; "
            "fibrenet collect {input.runs} --workflow-config {input.config} --out {output} "
            "> {log} 2>&1"

    rule:
        name:
            f"analyse{_suffix}"
        input:
            runs=f"{_prefix}runs.nc",
            # the analysis code: editing it reruns the analysis (and the figures)
            code=source_files("analysis/collect.py", "analysis/rheology.py", "analysis/signatures.py",
                              "analysis/series.py", "analysis/analyse.py", "analysis/design.py",
                              "analysis/variance.py", "units.py"),
        output:
            analysis=f"{_prefix}analysis.nc",
            csv=f"{_prefix}metrics.csv",
        log:
            f"{LOGS}/analyse{_suffix}.log",
        benchmark:
            f"{BENCH}/analyse{_suffix}.tsv"
        threads: threads_for("analyse")
        resources:
            runtime=resources_for("analyse", "runtime", 30),
            mem_mb=resources_for("analyse", "mem_mb", 8000),
        shell:
            "export NUMBA_NUM_THREADS={threads}; "
            "fibrenet analyse {input.runs} --out {output.analysis} --csv {output.csv} > {log} 2>&1"


# The configuration the results came from (after config/smoke.yaml or
# --config overrides), beside them; runs.nc and analysis.nc record per run what
# each run used (run id, code revision, EI, dt, schemes, N).
localrules:
    workflow_config,


rule workflow_config:
    output:
        f"{OUT}/config.yaml",
    params:
        config=json.dumps(config, sort_keys=True),
    log:
        f"{LOGS}/workflow_config.log",
    run:
        import yaml

        with open(output[0], "w") as fh:
            fh.write("# the workflow configuration of these results\n")
            yaml.safe_dump(json.loads(params.config), fh, sort_keys=True)
        with open(log[0], "w") as fh:
            print(f"wrote {output[0]} ({len(json.loads(params.config))} top-level keys)", file=fh)


# The paper's findings on the matrix (docs/results.md): one verdict per finding
# over every run, and each run's value and verdict where a finding has a
# per-run form.
rule matrix_findings:
    input:
        analysis=f"{OUT}/analysis.nc",
        code=source_files("analysis/findings.py", "analysis/design.py"),
    output:
        table=f"{OUT}/matrix_findings.csv",
        per_run=f"{OUT}/matrix_findings_per_run.csv",
    log:
        f"{LOGS}/matrix_findings.log",
    benchmark:
        f"{BENCH}/matrix_findings.tsv"
    threads: threads_for("analyse")
    resources:
        runtime=resources_for("analyse", "runtime", 30),
        mem_mb=resources_for("analyse", "mem_mb", 8000),
    shell:
        "fibrenet findings {input.analysis} --labels matrix --out {output.table} "
        "--per-run {output.per_run} > {log} 2>&1"
