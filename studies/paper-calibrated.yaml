# The paper's screening and optimum (as studies/paper.yaml) on the s50-1 line calibrated to the
# line test of Table 3 (configs/catenary/s50-1-calibrated.yaml, labelled as calibrated): do the
# Plackett-Burman ranking and the Table 7 optimum move towards the paper's?
name: paper-calibrated
base_config: ../configs/s50-1-305-calibrated.yaml
seed: 20131015
factors:
  - {name: M1, path: "pantograph.masses_kg[0]", percent: 10}
  - {name: M2, path: "pantograph.masses_kg[1]", percent: 10}
  - {name: M3, path: "pantograph.masses_kg[2]", percent: 10}
  - {name: K1, path: "pantograph.stiffnesses_N_m[0]", percent: 10}
  - {name: K2, path: "pantograph.stiffnesses_N_m[1]", percent: 10}
  - {name: C3, path: "pantograph.dampings_Ns_m[2]", percent: 10}
responses:
  - {name: Fm, statistic: mean_contact_force_N, speed_km_h: 305}
  - {name: sigma, statistic: std_contact_force_N, speed_km_h: 305}
  - {name: Fmax3s, statistic: stat_max_contact_force_N, speed_km_h: 305}
steps:
  - {type: plackett-burman, name: screening, runs: 12, responses: [Fm, sigma]}
  - {type: ccd, name: ccd, factors: [M1, M2, M3, K1, C3], responses: [sigma, Fmax3s],
     alpha: rotatable, variant: circumscribed, center_points: 1}
  - {type: fit-rsm, name: fit, design: ccd, responses: [sigma, Fmax3s]}
  - type: optimise-de
    name: de
    objective: surface
    surface: fit
    response: sigma
    constraints: [{response: Fmax3s, max: 350.0}]
    popsize: 20
    maxiter: 1000
    tol: 1.0e-6
    polish: true
