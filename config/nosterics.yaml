# The matrix without sterics: the calibration's best point before its steric
# half had run (Maxian's occupancy rule at 8 ends per site, w = 0.0625; N = 9;
# no sterics, no zero-strain relaxation), kept for comparison with the
# default (docs/results.md, "The matrix without sterics"). Layered on
# config/config.yaml:
#   snakemake all -j2 --configfile config/nosterics.yaml
results: results/nosterics
logs: logs/nosterics

network:
  binding_site_width: 0.0625
  # at 8 ends per site repeated links add up to springs of m K_c: the explicit
  # links of the construction need dt = 2.5e-5
  dt: 2.5e-5

shear:
  sterics: false
  relax_time: 0.0
  relax_ramp: 0.0
  # every run of this matrix went through at dt = 2e-3
  fallback_dt: []
