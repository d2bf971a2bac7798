# Differential evolution on the FE model itself (no surrogate): the paper's five CCD factors at
# +/- 10 %, rand/1/bin as in the paper, scipy's default population (15 per factor: 75 trial
# vectors a generation) and 20 generations after the initial one: 75 x 21 = 1575 FE runs, each
# generation's runs batched through the solver. tol 0: every generation runs (no early stop), so
# the run count is fixed. Compare its optimum with the surface optimum of studies/ccd.yaml.
name: de-fe
base_config: ../configs/s50-1-305.yaml
seed: 20131015
factors:
  - {name: M1, path: "pantograph.masses_kg[0]", percent: 10}
  - {name: M2, path: "pantograph.masses_kg[1]", percent: 10}
  - {name: M3, path: "pantograph.masses_kg[2]", percent: 10}
  - {name: K1, path: "pantograph.stiffnesses_N_m[0]", percent: 10}
  - {name: C3, path: "pantograph.dampings_Ns_m[2]", percent: 10}
responses:
  - {name: sigma, statistic: std_contact_force_N, speed_km_h: 305}
  - {name: Fmax3s, statistic: stat_max_contact_force_N, speed_km_h: 305}
steps:
  - type: optimise-de
    name: de
    objective: simulator
    response: sigma
    constraints: [{response: Fmax3s, max: 350.0}]
    strategy: rand1bin
    mutation: 0.8
    recombination: 0.9
    popsize: 15
    maxiter: 20
    tol: 0.0
    polish: false
