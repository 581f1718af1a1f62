# The runs of config/hydrodynamics.yaml with GMRES converged to rtol 1e-4
# from the extrapolated start (docs/decisions.md D36): the reference
# against which the layer's rtol 1e-2 runs, with either start, are judged.
# About 3 times the cost of a run at rtol 1e-2. Layered on both:
#   snakemake TARGETS -j1 --configfile config/hydrodynamics.yaml config/hydro_converged.yaml
results: results/hydro_converged
logs: logs/hydro_converged

shear:
  hydro_start: extrapolated
  hydro_rtol: 1.0e-4
  hydro_max_iter: 400
