# The runs of config/hydrodynamics.yaml with GMRES started from the
# extrapolated inter-fibre velocity 2 u^n - u^(n-1) (the default start)
# instead of the previous one, which that layer keeps (docs/decisions.md D36:
# at hydro_rtol 1e-2 the previous start biases G''_1 at 5% strain low by
# 5.5% over a whole run, the extrapolated one by 0.5%). Layered on both:
#   snakemake TARGETS -j1 --configfile config/hydrodynamics.yaml config/hydro_extrapolated.yaml
results: results/hydro_extrapolated
logs: logs/hydro_extrapolated

shear:
  hydro_start: extrapolated
