# fibrenet: Snakemake (>= 9) workflow reproducing the paper's run matrix
# (docs/model.md sections 1 and 11). See workflow/README.md.
#
#   snakemake -n                                   # plan the full matrix
#   snakemake --configfile config/smoke.yaml -c2   # shrunk matrix, < 3 min
#   snakemake --workflow-profile profiles/slurm    # on a SLURM cluster
#   snakemake calibration -j2 --configfile config/calibration.yaml
#   snakemake frequency_sweep                      # G'_1, G''_1 against the frequency

from snakemake.utils import min_version, validate

min_version("9.0")


configfile: "config/config.yaml"


validate(config, "workflow/schemas/config.schema.yaml")

include: "workflow/rules/common.smk"


wildcard_constraints:
    seed=r"\d+",
    variant="|".join(VARIANTS),
    amplitude=r"[0-9]+(\.[0-9]+)?(e-?[0-9]+)?",
    direction="x|y|z",


include: "workflow/rules/networks.smk"
include: "workflow/rules/shear.smk"
include: "workflow/rules/collect.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/calibration.smk"
include: "workflow/rules/frequency.smk"


rule all:
    default_target: True
    input:
        f"{OUT}/metrics.csv",
        f"{OUT}/config.yaml",
        f"{OUT}/matrix_findings.csv",
        expand(f"{OUT}/figures/fig{{name}}.{{ext}}", name=MATRIX_FIGURES, ext=["png", "pdf"]),


rule runs:
    """Only the 90 shear runs of the matrix (and their networks)."""
    input:
        MATRIX_RUNS,


rule sweep:
    """The strain-amplitude sweep and its figure."""
    input:
        expand(f"{OUT}/figures/fig{{name}}.{{ext}}", name=SWEEP_FIGURES, ext=["png", "pdf"]),
