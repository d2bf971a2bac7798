# The seed paper's screening (studies/pb.yaml: six pantograph parameters at +/- 10 %, a 12-run
# Plackett-Burman design) on the seed line built as two tension sections with a three-span
# overlap (configs/s50-1-overlap-305.yaml), at 305 km/h. The base config's window is the overlap's
# three spans (350 - 500 m); two responses take their own window, the overlap's middle span
# (400 - 450 m), where the head passes from one wire to the other. Then the EN 50119 verdict over
# speeds for the base design: panto study overlap --check en50119.
name: overlap
base_config: ../configs/s50-1-overlap-305.yaml
seed: 20131015
factors:
  - {name: M1, path: "pantograph.masses_kg[0]", percent: 10}
  - {name: M2, path: "pantograph.masses_kg[1]", percent: 10}
  - {name: M3, path: "pantograph.masses_kg[2]", percent: 10}
  - {name: K1, path: "pantograph.stiffnesses_N_m[0]", percent: 10}
  - {name: K2, path: "pantograph.stiffnesses_N_m[1]", percent: 10}
  - {name: C3, path: "pantograph.dampings_Ns_m[2]", percent: 10}
responses:
  - {name: sigma, statistic: std_contact_force_N, speed_km_h: 305}
  - {name: sigma_transfer, statistic: std_contact_force_N, speed_km_h: 305, window_m: [400.0, 450.0]}
  - {name: fmin_transfer, statistic: stat_min_contact_force_N, speed_km_h: 305, window_m: [400.0, 450.0]}
steps:
  - {type: plackett-burman, name: screening, runs: 12}
  - type: sweep
    name: speeds
    speeds_km_h: [250, 280, 305, 330]
    variants: [{name: base}]
