# The seed paper's optimisation (section 5): five factors (K2 dropped after screening) at +/- 10 %,
# a central composite design with one centre point (32 + 10 + 1 = 43 runs), a full quadratic
# surface of sigma, DE on the surface within the +/- 10 % bounds (Fm + 3 sigma < 350 N as a
# constraint), and an FE run of the optimum against the original.
name: ccd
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
  - {type: ccd, name: ccd, alpha: rotatable, variant: circumscribed, center_points: 1}
  - {type: fit-rsm, name: fit, design: ccd, responses: [sigma, Fmax3s]}
  - type: optimise-de
    name: de
    objective: surface
    surface: fit
    response: sigma
    constraints: [{response: Fmax3s, max: 350.0}]
    strategy: rand1bin
    mutation: 0.8
    recombination: 0.9
    popsize: 20
    maxiter: 1000
    tol: 1.0e-6
    polish: true
    verify: true
