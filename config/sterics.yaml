# The matrix on the point the calibration rule picks with the steric half of
# the sweep in (docs/calibration.md): Maxian's occupancy rule at 5 bound ends
# per site (w = 0.1; construction dt 5e-5), N = 9, sterics on (eps0 = 10,
# implicit contacts, a zero-strain relaxation of 0.1 with the strength
# ramped up over its first half). Flow x, three seeds. Layered on
# config/config.yaml:
#   snakemake -j2 --configfile config/sterics.yaml
results: results/sterics
logs: logs/sterics

network:
  binding_site_width: 0.1
  dt: 5.0e-5

directions: [x]

shear:
  sterics: true
  relax_time: 0.1
  relax_ramp: 0.5
  # a run the divergence guard stops starts again from the network at 1e-3
  # (4 of the 15 runs at 100% strain in flow x), recorded in its file
  fallback_dt: [1.0e-3]
