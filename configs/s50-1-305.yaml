# The seed paper's case: the Lee-Park 3-DOF pantograph (Table 1) on the s50-1 line at 305 km/h,
# statistics over the 5th and 6th spans (200-300 m), 0-20 Hz, 6th-order Butterworth.
catenary: s50-1
pantograph: lee-park-3dof
run:
  speeds_km_h: [305.0]
  element_length_m: 0.25
  time_step_s: 0.001
  integrator: newmark
  contact_stiffness_N_m: 50000.0
  rayleigh_mass_1_s: 0.0125       # as in the EN 50318 reference model (the paper gives none)
  rayleigh_stiffness_s: 1.0e-4
  window_spans: [5, 6]
  filter_cutoff_Hz: 20.0
  filter_order: 6
  start_position_m: 0.0
