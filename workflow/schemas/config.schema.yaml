$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  fibrenet workflow configuration (config/config.yaml). Validated at start-up
  by snakemake.utils.validate; an error names the offending key.
type: object
additionalProperties: false

definitions:
  positive_number: {type: number, exclusiveMinimum: 0}
  resources:
    type: object
    additionalProperties: false
    properties:
      runtime: {type: integer, minimum: 1, description: "minutes"}
      mem_mb: {type: integer, minimum: 1}
  threads: {type: integer, minimum: 1}

properties:
  results:
    type: string
    default: results
    description: folder for every output (networks, runs, datasets, figures, benchmarks)
  logs:
    type: string
    default: logs
    description: folder for the rule logs

  seeds:
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: integer, minimum: 0}
    description: network seeds; one constructed network per seed

  network:
    type: object
    additionalProperties: false
    properties:
      builder: {type: string, enum: [generate, random], default: generate}
      n_fibres: {type: integer, minimum: 2}
      box: {$ref: "#/definitions/positive_number"}
      n_tangent: {type: integer, minimum: 2, description: "N, tangent Chebyshev points"}
      radius: {$ref: "#/definitions/positive_number", description: "fibre radius a (default 0.008)"}
      link_cutoff: {$ref: "#/definitions/positive_number", description: "random builder only: largest distance of two linked sites (default 0.06)"}
      site_model: {type: string, enum: [one_link_per_site, one_link_per_pair, exclusive, site_capacity], default: one_link_per_pair}
      max_links_per_site: {type: integer, minimum: 0, default: 3, description: "0: unlimited (one_link_per_pair only)"}
      binding_site_width: {type: number, minimum: 0, description: "site_capacity only: width w, a site holds ceil(ds/w) bound ends (0: no cap)"}
      window_rule: {type: string, enum: [two_ell, ell_plus_d], description: "site_capacity only: binding window when 2 sqrt(kT/K_c) > ell"}
      dt: {$ref: "#/definitions/positive_number", description: "generate: Brownian time step (default 1e-4)"}
      t_min: {$ref: "#/definitions/positive_number", description: "generate: no stopping before this time (default 2)"}
      t_max: {$ref: "#/definitions/positive_number", description: "generate: time cap (default 10)"}
      steric_eps0: {type: number, minimum: 0, description: "generate: steric strength during construction (0: off)"}
    required: [builder, n_fibres, box, n_tangent]

  variants:
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z0-9_]+$"}
    additionalProperties:
      type: object
      additionalProperties: false
      properties:
        ei:
          type: array
          minItems: 1
          items: {$ref: "#/definitions/positive_number"}
          description: bending stiffness EI per subnetwork label 0, 1, ...
      required: [ei]

  amplitudes:
    type: array
    minItems: 1
    uniqueItems: true
    items: {$ref: "#/definitions/positive_number"}

  directions:
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: string, enum: [x, y, z]}

  shear:
    type: object
    additionalProperties: false
    properties:
      cycles: {$ref: "#/definitions/positive_number"}
      dt: {$ref: "#/definitions/positive_number"}
      samples_per_cycle: {type: integer, minimum: 1, default: 100}
      crosslink_stiffness: {type: number, minimum: 0, default: 800.0}
      mobility: {type: string, enum: [sbt, local], default: sbt}
      sterics: {type: boolean, default: false}
      steric_eps0: {type: number, minimum: 0, default: 1.0}
      steric_scheme: {type: string, enum: [implicit, explicit], default: implicit}
      steric_linearise:
        type: string
        enum: [current, predicted]
        default: current
        description: "implicit contacts linearised at X^n (current), or again at the step's first solution (predicted: second order in dt, two coupled solves per step)"
      relax_time: {type: number, minimum: 0, default: 0.0}
      relax_ramp: {type: number, minimum: 0, maximum: 1, default: 0.0}
      relax_dt: {$ref: "#/definitions/positive_number", description: "time step of the zero-strain relaxation (default: dt)"}
      fallback_dt:
        type: array
        items: {type: number, exclusiveMinimum: 0}
        default: []
        description: "smaller time steps, decreasing: a run the divergence guard stops starts again from the network at the next one"
      substeps_on_stop:
        type: integer
        minimum: 0
        not: {const: 1}
        default: 0
        description: "0: off; k >= 2: a shear step the divergence guard stops is first taken again as k steps of dt/k and the run goes on at dt"
      hydrodynamics: {type: boolean, default: false, description: "inter-fibre hydrodynamics in every step"}
      hydro_tol: {type: number, minimum: 1.0e-12, maximum: 0.1, default: 1.0e-3, description: "Ewald sum accuracy"}
      hydro_rtol: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 1.0e-3, description: "GMRES relative residual"}
      hydro_max_iter: {type: integer, minimum: 1, default: 40}
      hydro_radius: {$ref: "#/definitions/positive_number", description: "blob radius of the inter-fibre sum (default 2a)"}
      hydro_start: {type: string, enum: [extrapolated, previous], default: extrapolated, description: "GMRES start of a step: the extrapolation of the last two inter-fibre velocities (more accurate at a loose hydro_rtol) or the previous one"}
      hydro_recycle: {type: integer, minimum: 0, default: 0, description: "GMRES directions kept from earlier steps to precondition the next solves (0: none)"}
      hydro_relax: {type: boolean, default: true, description: "include the inter-fibre hydrodynamics in the zero-strain relaxation (false: relax with each fibre's own mobility, so that runs with and without them start from one state)"}
      link_scheme: {type: string, enum: [explicit, implicit], default: explicit}
      time_scheme: {type: string, enum: [backward_euler, crank_nicolson, bdf2], default: backward_euler}
      theta: {type: number, minimum: 0.5, exclusiveMaximum: 1.0, default: 0.5}
    required: [cycles, dt]

  sweep:
    type: object
    additionalProperties: false
    properties:
      variant: {type: string}
      seed: {type: integer, minimum: 0}
      direction: {type: string, enum: [x, y, z]}
      amplitudes:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/definitions/positive_number"}
    required: [variant, seed, direction, amplitudes]

  frequency_sweep:
    type: object
    additionalProperties: false
    description: >
      the frequency sweep (target `frequency_sweep`); every run uses the shear
      section with these cycles and dt = 1/(f * steps_per_cycle)
    properties:
      variant: {type: string}
      seed: {type: integer, minimum: 0}
      direction: {type: string, enum: [x, y, z]}
      amplitudes:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/definitions/positive_number"}
      frequencies:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/definitions/positive_number"}
        description: shear frequencies f in units of f_ref
      cycles: {$ref: "#/definitions/positive_number"}
      steps_per_cycle: {type: integer, minimum: 1, description: "time steps per cycle at every f; a multiple of shear.samples_per_cycle"}
      analysed_cycles: {type: integer, minimum: 1, default: 3, description: "last full cycles analysed"}
    required: [variant, seed, direction, amplitudes, frequencies, cycles, steps_per_cycle]

  calibration:
    type: object
    additionalProperties: false
    description: >
      the calibration study (config/calibration.yaml, target `calibration`);
      its network and shear keys override the sections of the same name
    properties:
      seeds: {type: array, minItems: 1, uniqueItems: true, items: {type: integer, minimum: 0}}
      directions: {type: array, minItems: 1, uniqueItems: true, items: {type: string, enum: [x, y, z]}}
      variants: {type: array, minItems: 1, uniqueItems: true, items: {type: string}}
      amplitudes: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/definitions/positive_number"}}
      cycles: {$ref: "#/definitions/positive_number"}
      analysed_cycles: {type: integer, minimum: 1}
      networks:
        type: object
        minProperties: 1
        propertyNames: {pattern: "^[A-Za-z0-9_.-]+$"}
        additionalProperties:
          type: object
          additionalProperties: false
          description: keys of the network section (no defaults here)
          properties:
            n_tangent: {type: integer, minimum: 2}
            site_model: {type: string, enum: [one_link_per_site, one_link_per_pair, exclusive, site_capacity]}
            max_links_per_site: {type: integer, minimum: 0}
            binding_site_width: {type: number, minimum: 0}
            window_rule: {type: string, enum: [two_ell, ell_plus_d]}
            dt: {$ref: "#/definitions/positive_number"}
            t_min: {$ref: "#/definitions/positive_number"}
            t_max: {$ref: "#/definitions/positive_number"}
            steric_eps0: {type: number, minimum: 0}
      points:
        type: object
        minProperties: 1
        propertyNames: {pattern: "^[A-Za-z0-9_.-]+$"}
        additionalProperties:
          type: object
          additionalProperties: false
          properties:
            network: {type: string, description: "a key of calibration.networks"}
            shear:
              type: object
              additionalProperties: false
              description: keys of the shear section (no defaults here)
              properties:
                dt: {$ref: "#/definitions/positive_number"}
                sterics: {type: boolean}
                steric_eps0: {type: number, minimum: 0}
                relax_time: {type: number, minimum: 0}
                relax_ramp: {type: number, minimum: 0, maximum: 1}
          required: [network]
    required: [seeds, directions, variants, amplitudes, cycles, networks, points]

  threads:
    type: object
    additionalProperties: false
    properties:
      network: {$ref: "#/definitions/threads", default: 1}
      shear: {$ref: "#/definitions/threads", default: 1}
      collect: {$ref: "#/definitions/threads", default: 1}
      analyse: {$ref: "#/definitions/threads", default: 1}
      figure: {$ref: "#/definitions/threads", default: 1}
    default: {}

  resources:
    type: object
    additionalProperties: false
    properties:
      network: {$ref: "#/definitions/resources"}
      shear: {$ref: "#/definitions/resources"}
      collect: {$ref: "#/definitions/resources"}
      analyse: {$ref: "#/definitions/resources"}
      figure: {$ref: "#/definitions/resources"}
    default: {}

required: [seeds, network, variants, amplitudes, directions, shear, sweep]
