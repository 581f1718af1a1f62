# One rule per figure (figure_2 ... figure_11, figure_sweep,
# figure_lissajous_mechanism). Each lists its own plotting module
# src/fibrenet/figures/fig{name}.py as an input, so editing one figure's code
# reruns only that figure. PNG and PDF come from two calls of the same command
# (matplotlib picks the format from the suffix).

for _name, _data in FIGURE_DATA.items():

    rule:
        name:
            f"figure_{_name}"
        input:
            runs=f"{_data}runs.nc",
            analysis=f"{_data}analysis.nc",
            module=figure_module(_name),
        output:
            png=report(
                f"{OUT}/figures/fig{_name}.png",
                caption=f"../report/fig{_name}.rst",
                category="Figures",
            ),
            pdf=f"{OUT}/figures/fig{_name}.pdf",
        params:
            name=_name,
        log:
            f"{LOGS}/figures/fig{_name}.log",
        benchmark:
            f"{BENCH}/figures/fig{_name}.tsv"
        threads: threads_for("figure")
        resources:
            runtime=resources_for("figure", "runtime", 15),
            mem_mb=resources_for("figure", "mem_mb", 4000),
        shell:
            "export NUMBA_NUM_THREADS={threads}; "
            "(fibrenet figure {params.name} --runs {input.runs} --analysis {input.analysis} "
            "--out {output.png} && "
            "fibrenet figure {params.name} --runs {input.runs} --analysis {input.analysis} "
            "--out {output.pdf}) > {log} 2>&1"
