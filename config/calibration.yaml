# The calibration study: the settings the paper does not fix (the linker
# occupancy rule's binding-site width w, N, the steric strength eps0), swept
# on the seed-1 network in flow x. Layered on config/config.yaml:
#   snakemake calibration -j2 --configfile config/calibration.yaml
# Every point runs the stiff and soft single networks and their double network
# at both amplitudes; `fibrenet findings` then tests each paper finding on
# each point (results/calibration/findings.csv, figures/figcalibration.png).
# N = 12 runs without sterics only (the steric runs cost about 3 times as
# much, and N = 12 against 9 is measured without them).
# The choice rule, fixed before the runs: the point that reproduces the most
# findings; ties go to the point nearer the paper (N = 9, sterics on), then to
# the cheaper one. docs/calibration.md has the table and the choice.
results: results/calibration
logs: logs/calibration

# the points' shear settings start from these (not from the matrix's sterics,
# relaxation, ramp and fallback step); each steric point sets its own
shear:
  sterics: false
  relax_time: 0.0
  relax_ramp: 0.0
  fallback_dt: []

network:
  # construction capped at the paper's T_f = 7.5 (a network that is steady
  # and percolating earlier stops at the first such sample after t = 2)
  t_max: 7.5

calibration:
  seeds: [1]
  directions: [x]
  variants: [single_lp10, single_lp2, double_10_2]
  amplitudes: [0.05, 1.0]
  # 6 cycles, the last 3 analysed (the runs of the matrix are periodic from
  # cycle 2, and a transient of 3 or more cycles is visible in 6)
  cycles: 6
  analysed_cycles: 3
  # Maxian's occupancy rule (site_capacity): N_u = 3 sites 0.5 apart, each
  # holding ceil(0.5 / w) bound linker ends: w = 0.25, 0.125, 0.1, 0.0833 and
  # 0.0625 give 2, 4, 5, 6 and 8 (5 at N = 9 only, between the 1.8 links per
  # fibre of 4 ends per site and the 6.1 of 6). Repeated links between two
  # sites act as one spring of m K_c, and the explicit links of the
  # construction need dt below about 4e-4 / m: the construction runs at
  # dt = 5e-5 at 5 ends per site and 2.5e-5 from 6 (at 1e-4, w = 0.0625 and
  # the uncapped rule w = 0 stretch a link to box/2 by t = 0.1), and at
  # dt = 1e-4 below 5. Every network states its dt, because config/config.yaml's
  # construction dt is the chosen point's. The uncapped limit is left out: it
  # needs dt <= 1e-5.
  networks:
    w0.25_n9: {n_tangent: 9, site_model: site_capacity, binding_site_width: 0.25, dt: 1.0e-04}
    w0.125_n9: {n_tangent: 9, site_model: site_capacity, binding_site_width: 0.125, dt: 1.0e-04}
    w0.1_n9: {n_tangent: 9, site_model: site_capacity, binding_site_width: 0.1, dt: 5.0e-05}
    w0.0833_n9: {n_tangent: 9, site_model: site_capacity, binding_site_width: 0.0833, dt: 2.5e-05}
    w0.0625_n9: {n_tangent: 9, site_model: site_capacity, binding_site_width: 0.0625, dt: 2.5e-05}
    w0.25_n12: {n_tangent: 12, site_model: site_capacity, binding_site_width: 0.25, dt: 1.0e-04}
    w0.125_n12: {n_tangent: 12, site_model: site_capacity, binding_site_width: 0.125, dt: 1.0e-04}
    w0.0833_n12: {n_tangent: 12, site_model: site_capacity, binding_site_width: 0.0833, dt: 2.5e-05}
    w0.0625_n12: {n_tangent: 12, site_model: site_capacity, binding_site_width: 0.0625, dt: 2.5e-05}
  points:
    w0.25_n9_eps0: {network: w0.25_n9, shear: {sterics: false}}
    w0.25_n9_eps10: {network: w0.25_n9, shear: {sterics: true, steric_eps0: 10.0, relax_time: 0.1, relax_ramp: 0.5}}
    w0.125_n9_eps0: {network: w0.125_n9, shear: {sterics: false}}
    w0.125_n9_eps10: {network: w0.125_n9, shear: {sterics: true, steric_eps0: 10.0, relax_time: 0.1, relax_ramp: 0.5}}
    w0.1_n9_eps0: {network: w0.1_n9, shear: {sterics: false}}
    w0.1_n9_eps10: {network: w0.1_n9, shear: {sterics: true, steric_eps0: 10.0, relax_time: 0.1, relax_ramp: 0.5}}
    w0.0833_n9_eps0: {network: w0.0833_n9, shear: {sterics: false}}
    w0.0833_n9_eps10: {network: w0.0833_n9, shear: {sterics: true, steric_eps0: 10.0, relax_time: 0.1, relax_ramp: 0.5}}
    w0.0625_n9_eps0: {network: w0.0625_n9, shear: {sterics: false}}
    w0.0625_n9_eps10: {network: w0.0625_n9, shear: {sterics: true, steric_eps0: 10.0, relax_time: 0.1, relax_ramp: 0.5}}
    w0.25_n12_eps0: {network: w0.25_n12, shear: {sterics: false}}
    w0.125_n12_eps0: {network: w0.125_n12, shear: {sterics: false}}
    w0.0833_n12_eps0: {network: w0.0833_n12, shear: {sterics: false}}
    w0.0625_n12_eps0: {network: w0.0625_n12, shear: {sterics: false}}
