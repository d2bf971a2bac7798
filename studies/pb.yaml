# The seed paper's screening (section 4, Table 5): six pantograph parameters at +/- 10 %,
# a 12-run Plackett-Burman design, responses Fm and sigma at 305 km/h.
name: pb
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
steps:
  - {type: plackett-burman, name: screening, runs: 12}
