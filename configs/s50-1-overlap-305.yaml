# The seed case (configs/s50-1-305.yaml: Lee & Park's pantograph on the s50-1 line at 305 km/h,
# the pantograph starting at the second support, 0-20 Hz) on the same line built as two tension
# sections with a three-span overlap (configs/catenary/s50-1-overlap.yaml). The window is the
# overlap's three spans, 350 - 500 m (the line's spans 8 - 10); run the plain line over the same
# window to compare:
#   panto simulate configs/s50-1-305.yaml --set 'run.window_spans=[8, 10]'
name: s50-1-overlap-305
catenary: s50-1-overlap
pantograph: lee-park-3dof
run:
  speeds_km_h: [305.0]
  element_length_m: 0.25
  time_step_s: 0.001
  integrator: newmark
  contact_stiffness_N_m: 50000.0
  rayleigh_mass_1_s: 0.0125
  rayleigh_stiffness_s: 1.0e-4
  window_spans: [8, 10]
  filter_cutoff_Hz: 20.0
  filter_order: 6
  start_position_m: 50.0
