# CALIBRATED -- not the documented assumptions of configs/catenary/s50-1.yaml, which stay the default.
# The s50-1 line of Lee & Park with three values the paper does not give fitted to the line test of
# its Table 3 (305 km/h: Fm 145.8 N, sigma 39.5 N, Fm + 3 sigma 264.3 N, Fm - 3 sigma 27.3 N) by
# `panto study calibrate-s50-1` (DE on the FE model, 264 runs + 21 profile runs; misfit 1.4e-5:
# every target within 0.5 %). Everything else is s50-1.yaml's.
#   steady_arm.mass_kg        1.53 kg   (assumed 1.0): pinned down (near-optimal 1.31 - 1.59 kg)
#   steady_arm.stiffness_N_m  972 N/m   (assumed 300): weakly determined (near-optimal 972 - 1747 N/m,
#                                       trading against the mass)
#   encumbrance_m             1.44 m    (assumed 1.4): NOT identifiable from these targets (any value in
#                                       1.0 - 1.8 m fits as well; this one is arbitrary)
# Four statistics at one speed are essentially one number (sigma: Fm is set by the static force,
# Fm +/- 3 sigma repeat sigma): they determine one combination of the steady arm's mass and
# stiffness, not three values. Use this file to ask "what if the line were like the one measured",
# not as a description of the real line's hardware.
name: s50-1 calibrated to Table 3's line test (steady arms, encumbrance)
n_spans: 10
span_length_m: 50.0
encumbrance_m: 1.44
contact_wire:
  tension_N: 20000.0
  line_density_kg_m: 1.334
  youngs_modulus_Pa: 1.8e11
  area_m2: 0.00015
messenger_wire:
  tension_N: 14000.0
  line_density_kg_m: 0.605
  youngs_modulus_Pa: 1.1e11
  area_m2: 6.549e-05
dropper_positions_m:
- 5.0
- 15.0
- 25.0
- 35.0
- 45.0
dropper_stiffness_N_m: 100000.0
dropper_line_density_kg_m: 0.117
contact_clamp_mass_kg: 0.195
messenger_clamp_mass_kg: 0.165
messenger_support_stiffness_N_m: 1.0e7
steady_arm:
  mass_kg: 1.533
  stiffness_N_m: 972.0
  hold: design_height
presag_m: 0.0
stagger_m: 0.2
