# The seed case on the s50-1 line calibrated to Table 3's line test (configs/catenary/s50-1-calibrated.yaml:
# steady arms fitted, labelled as calibrated); otherwise exactly configs/s50-1-305.yaml.
name: s50-1-305-calibrated
catenary:
  base: s50-1-calibrated
  n_spans: 13
pantograph: lee-park-3dof
run:
  speeds_km_h: [305.0]
  element_length_m: 0.25
  time_step_s: 0.001
  integrator: newmark
  contact_stiffness_N_m: 50000.0
  rayleigh_mass_1_s: 0.0125
  rayleigh_stiffness_s: 1.0e-4
  window_spans: [9, 10]
  filter_cutoff_Hz: 20.0
  filter_order: 6
  start_position_m: 50.0
