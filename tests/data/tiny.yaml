# A tiny, fast case for CLI and solver-agreement tests: 3 short spans, coarse mesh.
name: tiny
catenary:
  base: en50318-2002
  n_spans: 3
pantograph: en50318-2002
run:
  speeds_km_h: [250.0]
  element_length_m: 1.0
  time_step_s: 0.002
  contact_stiffness_N_m: 50000.0
  rayleigh_mass_1_s: 0.0125
  rayleigh_stiffness_s: 1.0e-4
  window_spans: [2, 2]
