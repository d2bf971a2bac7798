# EN 50318:2002 reference case: the method is accepted when every quantity is inside its range at
# 250 and 300 km/h. `panto validate en50318` runs this file.
catenary: en50318-2002
pantograph: en50318-2002
train:
  pantograph_offsets_m: [0.0]
run:
  speeds_km_h: [250.0, 300.0]
  element_length_m: 0.25
  time_step_s: 0.001
  integrator: newmark
  contact_stiffness_N_m: 50000.0
  rayleigh_mass_1_s: 0.0125
  rayleigh_stiffness_s: 1.0e-4
  window_spans: [5, 6]              # pantograph position 240-360 m
  filter_cutoff_Hz: 20.0
  filter_order: 6
  start_position_m: 0.0
