# The seed paper end to end: screening (Table 5, Fig. 7), central composite design (Appendix 1),
# quadratic surface and ANOVA (Eq. 2, Table 6), DE optimum (Table 7) with its FE verification,
# and the speed sweep of original and optimum (Figs. 8-9).
name: paper
base_config: ../configs/s50-1-305.yaml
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
  - type: sweep
    name: sweep
    speeds_km_h: [305, 320, 335, 350, 365, 380, 395, 410]
    variants:
      - {name: original}
      - {name: optimum, from_optimum: de}
