# The matrix of config/config.yaml with the second-order contact treatment:
# the implicit contacts linearised again at each step's first solution
# (steric_linearise: predicted, two coupled solves per step, 1.9x the cost of
# a step) and the zero-strain relaxation at its own step of 5e-4, so that
# every run of a network, and its fallback at dt = 1e-3, starts from the same
# relaxed state. On the seed-1 run at 5% strain this moves G''_1 at dt = 2e-3
# from 14% to 2.5% above its converged value (docs/decisions.md D35).
# Layered on config/config.yaml:
#   snakemake -j2 --configfile config/predicted.yaml
results: results/predicted
logs: logs/predicted

shear:
  steric_linearise: predicted
  relax_dt: 5.0e-4
