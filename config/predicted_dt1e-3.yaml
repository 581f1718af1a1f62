# config/predicted.yaml at dt = 1e-3, layered on it: the references
# without the interactions for the coupled runs of config/hydro_predicted.yaml
# that ran at dt = 1e-3 (config/hydro_predicted_dt1e-3.yaml, and the runs of
# config/hydro_predicted.yaml at 100% strain that fell back to 1e-3), so
# that both runs of each pair use one time step. A run of
# config/predicted.yaml that fell back to 1e-3 is bitwise the run of this
# layer (docs/decisions.md D32). Its network is the matrix's
# (results/networks/seed1.nc: the network rule builds it bitwise again, or
# a copy skips the construction). Layered on both:
#   snakemake TARGETS -j2 --configfile config/predicted.yaml config/predicted_dt1e-3.yaml
results: results/predicted_dt1e-3
logs: logs/predicted_dt1e-3

shear:
  dt: 1.0e-3
  fallback_dt: [5.0e-4]
