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


# The inter-fibre hydrodynamics' settings act only with shear.hydrodynamics:
# true, and set without it they would be ignored. Checked before `validate`,
# whose defaults would hide which keys the config files set.
_shear = config.get("shear")
if isinstance(_shear, dict) and _shear.get("hydrodynamics", False) is False:
    _hydro = sorted(k for k in _shear if k.startswith("hydro_"))
    if _hydro:
        raise ValueError(
            f"config keys {', '.join('shear.' + k for k in _hydro)}: no effect without "
            f"'shear.hydrodynamics: true'; set it, or leave them out"
        )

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
