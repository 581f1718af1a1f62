# config/hydro_predicted.yaml at dt = 1e-3: the coupled runs whose
# reference of config/predicted.yaml was stopped by the divergence guard at
# dt = 2e-3 and ran at its fallback dt = 1e-3 (at 100% strain in flow x:
# single l_p 5, double 10/2 and double 10/5 of seed 1; the coupled runs of
# single l_p 10 and 2 there fell back to 1e-3 themselves, and their
# references are in config/predicted_dt1e-3.yaml). Each pair then
# runs at one time step from one relaxed state (the relaxation, at
# relax_dt 5e-4 without the interactions, does not depend on dt), so the
# change the interactions make carries no time-step difference. About
# twice the cost of a run at 2e-3. Its network is the matrix's
# (results/networks/seed1.nc: the network rule builds it bitwise again, or
# a copy skips the construction). Layered on both:
#   snakemake TARGETS -j2 --configfile config/hydro_predicted.yaml config/hydro_predicted_dt1e-3.yaml
results: results/hydro_predicted_dt1e-3
logs: logs/hydro_predicted_dt1e-3

shear:
  dt: 1.0e-3
  fallback_dt: [5.0e-4]
