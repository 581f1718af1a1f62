# config/hydro_predicted_dt1e-3.yaml with inter-fibre blobs of 3a
# (hydro_radius 0.024) instead of 2a, for the coupled runs that stop with
# 2a. At 100% strain in flow x the coupled single l_p 10 of
# config/hydro_predicted.yaml stopped at dt = 2e-3 (step 1492) and, at the
# fallback 1e-3, again (step 1695), each time with the same step passing
# without the inter-fibre velocity: fibres closer than blobs of 2a resolve,
# where the coupled mobility is not positive (docs/decisions.md D31), as
# config/hydro_blobs3a.yaml does for the runs without sterics. Its network
# is the matrix's (results/networks/seed1.nc: the network rule builds it
# bitwise again, or a copy skips the construction). Layered last, after
# the two it modifies:
#   snakemake TARGETS -j1 --configfile config/hydro_predicted.yaml \
#       config/hydro_predicted_dt1e-3.yaml config/hydro_predicted_blobs3a.yaml
results: results/hydro_predicted_blobs3a
logs: logs/hydro_predicted_blobs3a

shear:
  hydro_radius: 0.024
