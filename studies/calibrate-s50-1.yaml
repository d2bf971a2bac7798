# The paper's s50-1 line, calibrated to the line test of its Table 3 (305 km/h: Fm 145.8 N, sigma
# 39.5 N, Fm + 3 sigma 264.3 N, Fm - 3 sigma 27.3 N). The paper gives the wires (Table 2); the
# steady arms and the encumbrance are assumptions in configs/catenary/s50-1.yaml (copied from the
# EN 50318 reference model). Three of them are fitted here, within plausible ranges, by DE on the
# FE model. Fm is set by the static force (145 N) whatever the catenary, so it carries little
# weight; Fm +/- 3 sigma repeat sigma, so the fit is essentially one number: expect one unknown,
# at most, to be pinned down (the step's verdicts say which).
#
# The result is shipped as configs/catenary/s50-1-calibrated.yaml, labelled as calibrated: it
# does not replace the documented assumptions (`panto study paper` keeps running on them).
name: calibrate-s50-1
base_config: ../configs/s50-1-305.yaml
seed: 20131015
factors:
  - {name: arm_stiffness, path: "catenary.steady_arm.stiffness_N_m", low: 100.0, high: 3000.0}
  - {name: arm_mass, path: "catenary.steady_arm.mass_kg", low: 0.5, high: 3.0}
  - {name: encumbrance, path: "catenary.encumbrance_m", low: 1.0, high: 1.8}
responses:
  - {name: sigma, statistic: std_contact_force_N, speed_km_h: 305}
steps:
  - type: calibrate
    name: calibrate
    unknowns: [arm_stiffness, arm_mass, encumbrance]
    targets:
      - {statistic: mean_contact_force_N, speed_km_h: 305, value: 145.8, weight: 0.1}
      - {statistic: std_contact_force_N, speed_km_h: 305, value: 39.5}
      - {statistic: stat_max_contact_force_N, speed_km_h: 305, value: 264.3}
      - {statistic: stat_min_contact_force_N, speed_km_h: 305, value: 27.3}
    popsize: 8
    maxiter: 10
    profile_points: 7
smoke:
  set:
    catenary.n_spans: 6
    run.window_spans: [4, 4]
    run.element_length_m: 1.0
    run.time_step_s: 0.002
  steps:
    calibrate: {popsize: 4, maxiter: 1, profile_points: 3}
