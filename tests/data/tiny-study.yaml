# A tiny study on the tiny config, for CLI tests: every step type.
name: tiny-study
base_config: tiny.yaml
seed: 7
jobs: 2
factors:
  - {name: M1, path: "pantograph.masses_kg[0]", percent: 10}
  - {name: K1, path: "pantograph.stiffnesses_N_m[0]", percent: 10}
  - {name: C2, path: "pantograph.dampings_Ns_m[1]", low: 70.0, high: 110.0}
responses:
  - {name: Fm, statistic: mean_contact_force_N, speed_km_h: 250}
  - {name: sigma, statistic: std_contact_force_N, speed_km_h: 250}
steps:
  - {type: plackett-burman, name: screening}
  - {type: ccd, name: ccd, factors: [M1, K1], alpha: face-centred, variant: faced}
  - {type: fit-rsm, name: fit, design: ccd}
  - {type: optimise-de, name: de, objective: surface, surface: fit, response: sigma, popsize: 6, maxiter: 20}
  - type: sweep
    name: sweep
    speeds_km_h: [200, 250]
    variants: [{name: original}, {name: optimum, from_optimum: de}]
