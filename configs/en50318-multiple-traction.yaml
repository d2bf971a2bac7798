# Two units in multiple traction on the EN 50318 line: pantographs 200 m apart. Each pantograph's
# statistics are reported over the same window of the line (spans 5-6); the trailing one runs in
# the leading one's wake. The line is the EN 50318:2002 reference catenary (the standard itself
# has no acceptance ranges for two pantographs).
catenary: en50318-2002
pantograph: en50318-2002
train:
  pantograph_offsets_m: [0.0, 200.0]
run:
  speeds_km_h: [250.0]
  element_length_m: 0.25
  time_step_s: 0.001
  contact_stiffness_N_m: 50000.0
  rayleigh_mass_1_s: 0.0125
  rayleigh_stiffness_s: 1.0e-4
  window_spans: [5, 6]
  start_position_m: 0.0
