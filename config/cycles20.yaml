# The runs at 100% strain in flow x for the paper's 20 cycles (the last 5
# analysed), on the matrix's networks and settings: how far the steric runs
# are from periodic after 8 cycles, and the 100% findings on 20 cycles
# (docs/results.md, "Periodicity"). 15 runs. Layered on config/config.yaml:
#   snakemake results/cycles20/matrix_findings.csv -j2 --configfile config/cycles20.yaml
results: results/cycles20
logs: logs/cycles20

amplitudes: [1.0]
directions: [x]

shear:
  cycles: 20
