# The seed paper's case: the Lee-Park 3-DOF pantograph (Table 1) on the s50-1 line at 305 km/h,
# contact force 0-20 Hz (6th-order Butterworth, zero phase), statistics over two spans.
#
# The paper models 10 spans and evaluates spans 5-6 with the pantograph starting at the first
# support. In this model that window lies inside the start-up transient (the pantograph's slow
# mode on the catenary, about 0.85 Hz, decays over some 6 spans): moving the start by one span
# moves sigma there by 4.8 %. So the seed case models 13 spans of the same line: the pantograph
# starts at the second support (x = 50 m, so a start one span earlier exists on the line), and the
# window is spans 9-10 (400-500 m), 7 spans after the start and 3 before the far anchor, where
# moving the start one span earlier changes sigma by 0.3 % and the far anchor has no effect
# (13 and 14 spans give the same window statistics). tests/validation/test_seed_case.py checks it.
name: s50-1-305
catenary:
  base: s50-1
  n_spans: 13
pantograph: lee-park-3dof
run:
  speeds_km_h: [305.0]
  element_length_m: 0.25
  time_step_s: 0.001
  integrator: newmark
  contact_stiffness_N_m: 50000.0
  rayleigh_mass_1_s: 0.0125       # as in the EN 50318 reference model (the paper gives none)
  rayleigh_stiffness_s: 1.0e-4
  window_spans: [9, 10]
  filter_cutoff_Hz: 20.0
  filter_order: 6
  start_position_m: 50.0
