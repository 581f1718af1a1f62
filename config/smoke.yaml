# Smoke test: the same matrix (all variants, amplitudes, directions), shrunk
# to a few steps per run so the whole workflow finishes in under 3 minutes
# (on 2 cores), with every mechanism on: links, sterics, both subnetworks.
# Layered on config/config.yaml (keys given here override it):
#   snakemake --configfile config/smoke.yaml --cores 2
seeds: [1]
results: results/smoke   # never where the full matrix's results go
logs: logs/smoke
network:
  # straight random fibres (fibrenet random-network; the Brownian construction
  # takes minutes): in a box of 1 with sites up to 0.3 apart linked, every fibre
  # carries 2 or 3 links (15 links), 6 fibres in each subnetwork
  builder: random
  n_fibres: 12
  box: 1.0
  n_tangent: 8
  radius: 0.02           # thicker than the paper's 0.008 so that contacts occur
  link_cutoff: 0.3
shear:
  cycles: 2              # the analysis needs at least one full cycle
  dt: 0.01               # 200 steps per run (implicit links keep it stable)
  samples_per_cycle: 100
  link_scheme: implicit
  # sterics on as in the full matrix (contacts at gamma_0 = 1 bring fibres
  # to 0.8 a), without its zero-strain relaxation: every mechanism of the
  # model runs in the smoke test
  sterics: true
  steric_eps0: 10.0
  relax_time: 0.0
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
