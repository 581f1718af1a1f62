# The seed-1 network of the matrix without sterics (config/nosterics.yaml: 8
# ends per site, w = 0.0625) with inter-fibre hydrodynamics (the periodic
# sheared Ewald sum over the other fibres and the images, coupled by GMRES;
# docs/model.md section 3): the five variants of config/config.yaml (a layer
# cannot remove variants) at both amplitudes, flow x, 10 runs of 6 cycles
# (the last 5 analysed; the runs without sterics are periodic from cycle 2).
# The same runs without the interactions are in the matrix of
# config/nosterics.yaml. Layered on config/config.yaml:
#   snakemake results/hydrodynamics/matrix_findings.csv -j2 --configfile config/hydrodynamics.yaml
# Cost per step: docs/performance.md, "Inter-fibre hydrodynamics".
results: results/hydrodynamics
logs: logs/hydrodynamics

seeds: [1]
directions: [x]

network:
  binding_site_width: 0.0625
  dt: 2.5e-5

shear:
  cycles: 6
  sterics: false
  relax_time: 0.0
  relax_ramp: 0.0
  fallback_dt: []
  hydrodynamics: true
  hydro_tol: 1.0e-3
  # 1e-2: about 1% of u_I per step, the setting of the one-cycle comparison
  # in docs/results.md (2.2 and 5.8 GMRES iterations per step at 5% and 100%)
  hydro_rtol: 1.0e-2
  hydro_max_iter: 100
  # the previous step's velocity as the GMRES start, as these runs were made:
  # at this rtol it puts G''_1 at 5% about 5% low (docs/decisions.md D36);
  # config/hydro_extrapolated.yaml layers the default start on this
  hydro_start: previous
