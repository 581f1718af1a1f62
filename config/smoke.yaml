# Smoke test: the same matrix (all variants, amplitudes, directions), shrunk
# to a few steps per run so the whole workflow finishes in under 3 minutes.
# Layered on config/config.yaml (keys given here override it):
#   snakemake --configfile config/smoke.yaml --cores 2
seeds: [1]
results: results/smoke   # never where the full matrix's results go
logs: logs/smoke
network:
  # random until the Brownian builder (fibrenet generate) lands
  builder: random
  n_fibres: 12
  box: 1.5
  n_tangent: 8
shear:
  cycles: 2              # the analysis needs at least one full cycle
  dt: 0.01               # 200 steps per run (implicit links keep it stable)
  samples_per_cycle: 100
  link_scheme: implicit
sweep:
  variant: single_lp10
  seed: 1
  direction: x
  amplitudes: [0.05, 0.1, 0.2, 0.4, 0.7, 1.0]
resources:
  network: {runtime: 10, mem_mb: 1000}
  shear: {runtime: 10, mem_mb: 1000}
  collect: {runtime: 10, mem_mb: 1000}
  analyse: {runtime: 10, mem_mb: 1000}
  figure: {runtime: 10, mem_mb: 1000}
