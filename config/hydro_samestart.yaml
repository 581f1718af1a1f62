# config/hydro_sterics.yaml with the zero-strain relaxation made without
# the inter-fibre hydrodynamics (hydro_relax: false): each coupled run
# starts its shear from the state of the matrix's run of the same network
# (results/runs), so that the two differ only in the shear's
# hydrodynamics. A relaxation with the interactions ends in another state,
# and at 5% strain in flow x that alone moved the G'_1 change by 3-7
# points in the five networks (docs/results.md, "The same start"). Seed 1,
# flows x, y and z
# (30 runs). Layered on config/config.yaml:
#   snakemake TARGETS -j2 --configfile config/hydro_samestart.yaml
results: results/hydro_samestart
logs: logs/hydro_samestart

seeds: [1]
directions: [x, y, z]

shear:
  hydrodynamics: true
  hydro_tol: 1.0e-3
  # about 1% of u_I per step, as config/hydrodynamics.yaml
  hydro_rtol: 1.0e-2
  hydro_max_iter: 100
  hydro_start: extrapolated
  hydro_relax: false
