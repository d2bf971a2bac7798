# The seed paper's Figs. 8-9: the original pantograph (Table 1) and the paper's optimum (Table 7)
# from 305 to 410 km/h, with the EN 50119 verdict per speed and the highest admissible speed.
# `panto study paper` sweeps our own optimum instead.
name: speed-sweep
base_config: ../configs/s50-1-305.yaml
seed: 20131015
factors:
  - {name: M1, path: "pantograph.masses_kg[0]", percent: 10}
responses:
  - {name: sigma, statistic: std_contact_force_N, speed_km_h: 305}
steps:
  - type: sweep
    name: sweep
    speeds_km_h: [305, 320, 335, 350, 365, 380, 395, 410]
    variants:
      - {name: original}
      - name: paper-optimum
        set:
          "pantograph.masses_kg[0]": 5.4
          "pantograph.masses_kg[1]": 10.8
          "pantograph.masses_kg[2]": 9.0
          "pantograph.stiffnesses_N_m[0]": 13574.0
          "pantograph.dampings_Ns_m[2]": 71.4
