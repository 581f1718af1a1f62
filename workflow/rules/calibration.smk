# The calibration study (config/calibration.yaml, target `calibration`): the
# linker rule, N and the steric strength, which the paper does not fix, swept
# on a few networks; every point's runs are collected and analysed like the
# matrix, then `fibrenet findings` tests the paper's findings on each point
# and one figure shows the table. Networks are shared by the points that use
# the same construction settings.

import re

CAL = config.get("calibration") or {}
CAL_OUT = OUT  # config/calibration.yaml sets results: results/calibration
CAL_NETWORKS = list(CAL.get("networks", {}))
CAL_POINTS = list(CAL.get("points", {}))

for _point, _spec in CAL.get("points", {}).items():
    if _spec["network"] not in CAL.get("networks", {}):
        raise ValueError(
            f"config key 'calibration.points.{_point}.network': "
            f"{_spec['network']!r} is not one of calibration.networks {CAL_NETWORKS}"
        )
for _v in CAL.get("variants", []):
    if _v not in config["variants"]:
        raise ValueError(
            f"config key 'calibration.variants': {_v!r} is not one of the variants {VARIANTS}"
        )


wildcard_constraints:
    point="|".join(map(re.escape, CAL_POINTS)) or "none",
    cnet="|".join(map(re.escape, CAL_NETWORKS)) or "none",


def calibration_network_settings(name):
    """config's `network` with the calibration network `name`'s keys over it."""
    return {**config["network"], **CAL["networks"][name]}


def calibration_shear_settings(point):
    """config's `shear` with the point's `shear` keys and the study's cycles over it."""
    return {**config["shear"], "cycles": CAL["cycles"], **CAL["points"][point].get("shear", {})}


def calibration_runs(point):
    return expand(
        f"{CAL_OUT}/{point}/runs/{{variant}}/gamma{{amplitude}}/{{direction}}/seed{{seed}}.nc",
        variant=CAL["variants"],
        amplitude=[str(float(a)) for a in CAL["amplitudes"]],
        direction=CAL["directions"],
        seed=CAL["seeds"],
    )


rule calibration_network:
    output:
        f"{CAL_OUT}/networks/{{cnet}}/seed{{seed}}.nc",
    params:
        command=lambda w: network_args(calibration_network_settings(w.cnet), w.seed),
    log:
        f"{LOGS}/networks/{{cnet}}/seed{{seed}}.log",
    benchmark:
        f"{BENCH}/networks/{{cnet}}/seed{{seed}}.tsv"
    threads: threads_for("network")
    resources:
        runtime=resources_for("network", "runtime", 120),
        mem_mb=resources_for("network", "mem_mb", 2000),
    shell:
        NETWORK_SHELL


rule calibration_shear:
    input:
        network=lambda w: f"{CAL_OUT}/networks/{CAL['points'][w.point]['network']}/seed{w.seed}.nc",
    output:
        f"{CAL_OUT}/{{point}}/runs/{{variant}}/gamma{{amplitude}}/{{direction}}/seed{{seed}}.nc",
    params:
        ei=shear_ei,
        options=lambda w: shear_options(calibration_shear_settings(w.point)),
    log:
        f"{LOGS}/{{point}}/runs/{{variant}}/gamma{{amplitude}}/{{direction}}/seed{{seed}}.log",
    benchmark:
        f"{BENCH}/{{point}}/runs/{{variant}}/gamma{{amplitude}}/{{direction}}/seed{{seed}}.tsv"
    threads: threads_for("shear")
    resources:
        runtime=resources_for("shear", "runtime", 1440),
        mem_mb=resources_for("shear", "mem_mb", 4000),
    shell:
        SHEAR_SHELL


rule calibration_collect:
    input:
        runs=lambda w: calibration_runs(w.point),
        config=f"{OUT}/config.yaml",
    output:
        f"{CAL_OUT}/{{point}}/runs.nc",
    log:
        f"{LOGS}/{{point}}/collect.log",
    benchmark:
        f"{BENCH}/{{point}}/collect.tsv"
    threads: threads_for("collect")
    resources:
        runtime=resources_for("collect", "runtime", 30),
        mem_mb=resources_for("collect", "mem_mb", 8000),
    shell:
        "export NUMBA_NUM_THREADS={threads}; "
        "fibrenet collect {input.runs} --workflow-config {input.config} --out {output} "
        "> {log} 2>&1"


rule calibration_analyse:
    input:
        runs=f"{CAL_OUT}/{{point}}/runs.nc",
        code=source_files("analysis/collect.py", "analysis/rheology.py", "analysis/signatures.py",
                              "analysis/series.py", "analysis/analyse.py", "analysis/design.py",
                              "analysis/variance.py", "units.py"),
    output:
        analysis=f"{CAL_OUT}/{{point}}/analysis.nc",
        csv=f"{CAL_OUT}/{{point}}/metrics.csv",
    log:
        f"{LOGS}/{{point}}/analyse.log",
    params:
        cycles=CAL.get("analysed_cycles", 5),
    benchmark:
        f"{BENCH}/{{point}}/analyse.tsv"
    threads: threads_for("analyse")
    resources:
        runtime=resources_for("analyse", "runtime", 30),
        mem_mb=resources_for("analyse", "mem_mb", 8000),
    shell:
        "export NUMBA_NUM_THREADS={threads}; "
        "fibrenet analyse {input.runs} --cycles {params.cycles} "
        "--out {output.analysis} --csv {output.csv} > {log} 2>&1"


rule calibration_findings:
    input:
        analyses=expand(f"{CAL_OUT}/{{point}}/analysis.nc", point=CAL_POINTS),
        code=source_files("analysis/findings.py", "analysis/design.py",
                          "figures/figcalibration.py"),
    output:
        table=f"{CAL_OUT}/findings.csv",
        png=f"{OUT}/figures/figcalibration.png",
        pdf=f"{OUT}/figures/figcalibration.pdf",
    params:
        labels=" ".join(CAL_POINTS),
    log:
        f"{LOGS}/findings.log",
    benchmark:
        f"{BENCH}/findings.tsv"
    shell:
        "fibrenet findings {input.analyses} --labels {params.labels} --out {output.table} "
        "--figure {output.png} {output.pdf} > {log} 2>&1"


rule calibration:
    """The calibration study: findings table and figure."""
    input:
        f"{CAL_OUT}/findings.csv",
        f"{OUT}/figures/figcalibration.png",
