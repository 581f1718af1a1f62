# The runs of config/hydrodynamics.yaml with inter-fibre blobs of 3a
# (hydro_radius 0.024) instead of 2a. Single l_p 2 at 100% strain stops with
# blobs of 2a: its bundles close to 2-3a and the coupled mobility becomes
# indefinite there (docs/results.md); with 3a it stays positive. Layered on
# both:
#   snakemake TARGETS -j1 --configfile config/hydrodynamics.yaml config/hydro_blobs3a.yaml
results: results/hydro_blobs3a
logs: logs/hydro_blobs3a

shear:
  hydro_radius: 0.024
