# The paper's run matrix (docs/model.md sections 1 and 11).
# 3 networks (one per seed, shared by all variants) and
# 5 variants x 2 amplitudes x 3 directions x 3 seeds = 90 shear runs.

seeds: [1, 2, 3]

# Output folders: every network, run, dataset, figure and benchmark goes under
# `results`, every rule log under `logs` (config/smoke.yaml uses results/smoke
# and logs/smoke, so that the smoke run never mixes with the full matrix).
results: results
logs: logs

# Network construction.
network:
  # "generate": Brownian construction with dynamic cross-linking (docs/model.md section 5);
  # "random": straight random fibres with nearby links (test bed).
  builder: generate
  n_fibres: 300         # double network: labels 0 and 1, 150 each
  box: 1.5              # periodic cube side L_d
  n_tangent: 9          # N, tangent Chebyshev points (positions N + 1), as the paper's Table 3
  # Linker occupancy: Maxian's rule (site_capacity, docs/kinetics.md): every bound
  # end, dangling ones included, counts against a site's capacity ceil(ds / w);
  # N_u = 3 sites 0.5 apart and w = 0.1 give 5 ends per site. Chosen by the
  # calibration study (docs/calibration.md): the most paper findings of all
  # widths, N and eps0 (a tie with 8 ends per site without sterics, which goes
  # to sterics on by the rule fixed in advance). one_link_per_pair
  # (max_links_per_site) is kept for comparison.
  site_model: site_capacity
  binding_site_width: 0.1
  window_rule: two_ell
  # repeated links between two sites add up to one spring of m K_c, so the
  # explicit links of the construction need dt = 5e-5 at 5 ends per site
  # (2.5e-5 from 6; at 1e-4 a link stretched to box/2 by t = 0.1)
  dt: 5.0e-5
  # construction: the first steady, percolating sample after t = 2, at the
  # latest the paper's T_f = 7.5
  t_max: 7.5

# Bending stiffness EI per subnetwork label [label 0, label 1];
# EI = 2 eps / chi (docs/model.md section 1): l_p 10 -> 6.557, 5 -> 3.279, 2 -> 1.311.
variants:
  single_lp10: {ei: [6.557, 6.557]}
  single_lp5:  {ei: [3.279, 3.279]}
  single_lp2:  {ei: [1.311, 1.311]}
  double_10_2: {ei: [6.557, 1.311]}
  double_10_5: {ei: [6.557, 3.279]}

amplitudes: [0.05, 1.0]   # strain amplitude gamma_0
directions: [x, y, z]     # flow direction

shear:
  # 8 cycles, the last 5 analysed (`fibrenet analyse` default). The paper runs
  # 20. At 5% strain the steric runs are periodic within a few per cent from
  # cycle 4; at 100% they are chaotic and drift (G'_1 of cycles 16-20 4.8%
  # below cycles 4-8, median of the 15 flow-x runs of config/cycles20.yaml;
  # docs/results.md, "Periodicity"), so 20 cycles do not make them periodic.
  # 8 cycles keep the 90-run matrix to about 1.6 h of 2 cores (124 s of CPU
  # per run); 20 would take about 4.5 h.
  cycles: 8
  # Time step (paper: 1e-5). With BDF2 and implicit links and tension, on the
  # generated seed-1 network (5 cycles, docs/decisions.md D10): G'_1 within 4e-6 and
  # G''_1 within 0.3% (gamma_0 = 1; 0.04% at 0.05) of the converged value at
  # dt = 2e-3 (dt = 1e-3: G''_1 within 0.07%, at twice the cost).
  dt: 2.0e-3
  samples_per_cycle: 100
  crosslink_stiffness: 800.0   # K_c
  # implicit: coupled implicit cross-linkers (core.coupled), explicit: springs
  # at the start of the step (needs dt below the link relaxation time ~1e-4)
  link_scheme: implicit
  # bdf2: second order and L-stable (the stiff bending modes of rough thermal
  # fibres are damped); stable on the generated networks once fibre tension is
  # implicit. backward_euler is first order (G''_1 off by 22% at dt = 1e-3);
  # crank_nicolson crumples generated networks (docs/decisions.md D10).
  time_scheme: bdf2
  mobility: sbt                # sbt (local drag + finite part) or local
  # Sterics: implicit contacts (docs/decisions.md D19), eps0 = 10, as the paper
  # includes them. They keep fibres ~2a apart at gamma_0 = 1 (median closest
  # approach 2.4a) as docs/model.md asks; a step costs about 3x one without
  # (docs/performance.md), and at this dt G''_1 at 5% strain is not resolved:
  # the contacts' linearisation at X^n is first order, and puts it 14% above
  # its converged value on the seed-1 run (docs/decisions.md D35;
  # config/predicted.yaml is the second-order treatment). The networks are built
  # without sterics (D7), so their crossing fibres are pushed apart in a
  # zero-strain relaxation of 0.1 whose strength ramps up over its first half
  # (D30). config/nosterics.yaml is the matrix without them.
  sterics: true
  steric_eps0: 10.0
  steric_scheme: implicit
  steric_linearise: current
  relax_ramp: 0.5
  # a run the divergence guard stops (a few runs at 100% strain with sterics)
  # starts again from the network at dt = 1e-3, recorded in its file
  fallback_dt: [1.0e-3]
  # time at zero strain before each shear run (0: none)
  relax_time: 0.1

# Strain-amplitude sweep (target `sweep`): one variant, seed and direction.
sweep:
  variant: single_lp10
  seed: 1
  direction: x
  amplitudes: [0.05, 0.1, 0.2, 0.4, 0.7, 1.0]

# Frequency sweep (target `frequency_sweep`): one variant, seed and direction
# at every frequency f (in units of the reference frequency f_ref that sets
# the time and stress units) and amplitude, on the matrix's network of that
# seed. Each run uses the `shear` settings with these cycles and
# dt = 1/(f * steps_per_cycle) (a multiple of shear.samples_per_cycle), so
# every f has the same steps per cycle; the last analysed_cycles are analysed.
frequency_sweep:
  variant: single_lp10
  seed: 1
  direction: x
  amplitudes: [0.05, 1.0]
  frequencies: [0.1, 0.2, 0.5, 1, 2, 5, 10]
  cycles: 5
  steps_per_cycle: 500
  analysed_cycles: 3

# Numba threads per job (also Snakemake's `threads:`). With many independent
# shear runs, 1 thread per run and several runs in parallel uses cores best.
threads:
  network: 1
  shear: 1
  collect: 1
  analyse: 1
  figure: 1

# Per-rule resources (used by cluster executors, see profiles/slurm).
resources:
  network: {runtime: 120, mem_mb: 2000}
  shear: {runtime: 1440, mem_mb: 4000}
  collect: {runtime: 30, mem_mb: 8000}
  analyse: {runtime: 30, mem_mb: 8000}
  figure: {runtime: 15, mem_mb: 4000}
