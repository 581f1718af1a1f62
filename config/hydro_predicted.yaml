# config/hydro_samestart.yaml with the second-order contact treatment of
# config/predicted.yaml (steric_linearise: predicted, the zero-strain
# relaxation at relax_dt 5e-4): each coupled run starts from the state of
# the run of config/predicted.yaml on the same network (results/predicted),
# its reference without the interactions. At dt = 2e-3 the contacts'
# first-order error of the default treatment adds about as much to G''_1
# with as without the interactions, so the G''_1 difference is converged
# but its percentage reads low; with this treatment both runs are within a
# few per cent of their converged G''_1 (docs/results.md, "The same
# start"). Seed 1, flows x, y and z (30 runs). Layered on config/config.yaml:
#   snakemake TARGETS -j2 --configfile config/hydro_predicted.yaml
# and the references:
#   snakemake results/predicted/runs/VARIANT/gammaA/DIR/seed1.nc -j2 \
#       --configfile config/predicted.yaml
results: results/hydro_predicted
logs: logs/hydro_predicted

seeds: [1]
directions: [x, y, z]

shear:
  steric_linearise: predicted
  relax_dt: 5.0e-4
  hydrodynamics: true
  hydro_tol: 1.0e-3
  # about 1% of u_I per step, as config/hydrodynamics.yaml
  hydro_rtol: 1.0e-2
  hydro_max_iter: 100
  hydro_start: extrapolated
  hydro_relax: false
