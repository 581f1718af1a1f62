# The matrix's own model (config/config.yaml: 5 ends per site, sterics with
# the zero-strain relaxation, 8 cycles) with inter-fibre hydrodynamics added:
# the five variants at both amplitudes on seed 1, flows x, y and z (30 runs).
# With sterics the fibres stay about 2a apart, which the blobs of 2a
# resolve. The same runs without the interactions are the matrix's
# (results/runs). Layered on
# config/config.yaml:
#   snakemake TARGETS -j2 --configfile config/hydro_sterics.yaml
results: results/hydro_sterics
logs: logs/hydro_sterics

seeds: [1]
directions: [x, y, z]

shear:
  hydrodynamics: true
  hydro_tol: 1.0e-3
  # about 1% of u_I per step, as config/hydrodynamics.yaml
  hydro_rtol: 1.0e-2
  hydro_max_iter: 100
  hydro_start: extrapolated
