# CALIBRATED, not the documented assumptions: catenary.steady_arm.stiffness_N_m,
#   catenary.steady_arm.mass_kg, catenary.encumbrance_m of 's50-1 (Lee & Park, Korean high-speed
#   line)' fitted by the calibrate step 'calibrate' of calibrate-s50-1.yaml (DE on the FE model) to
#   the measured targets (value +/- uncertainty): mean_contact_force_N@305kmh 145.8 +/- 7.29;
#   std_contact_force_N@305kmh 39.5 +/- 1.98; stat_max_contact_force_N@305kmh 264.3 +/- 13.2;
#   stat_min_contact_force_N@305kmh 27.3 +/- 1.37.
# 301 FE runs; misfit 1.38e-05 (weighted mean squared relative residual); the best run's worst
#   target is 0.09 uncertainties off.
# catenary.steady_arm.stiffness_N_m = 971.809 (was 300): weakly determined -- best 971.809;
#   consistent with the measurement (every target within its uncertainty) from 796.4 to 1708.97 with
#   the others at their best (31 % of its range [100, 3000]); over the search's 32 consistent runs
#   from 334.175 to 1774.25 (50 %)
# catenary.steady_arm.mass_kg = 1.53308 (was 1): weakly determined -- best 1.53308; consistent with
#   the measurement (every target within its uncertainty) from 1.48771 to 1.57433 with the others at
#   their best (3 % of its range [0.5, 3]); over the search's 32 consistent runs from 0.830679 to
#   1.60563 (31 %)
# catenary.encumbrance_m = 1.43988 (was 1.4): not identifiable from these targets -- best 1.43988;
#   consistent with the measurement (every target within its uncertainty) from 1 (the end of its
#   range) to 1.8 (the end of its range) with the others at their best (100 % of its range [1,
#   1.8]); over the search's 32 consistent runs from 1 to 1.8 (100 %)
# Everything else is the base config's. Misfit and each value's identifiability: calibration.json
#   and spread.csv beside the study's output.
name: s50-1 (Lee & Park, Korean high-speed line) -- calibrated to measured data
n_spans: 13
span_length_m: 50.0
spans: null
encumbrance_m: 1.439879716416992
contact_wire:
  tension_N: 20000.0
  line_density_kg_m: 1.334
  bending_stiffness_Nm2: null
  youngs_modulus_Pa: 180000000000.0
  area_m2: 0.00015
  second_moment_m4: null
messenger_wire:
  tension_N: 14000.0
  line_density_kg_m: 0.605
  bending_stiffness_Nm2: null
  youngs_modulus_Pa: 110000000000.0
  area_m2: 6.549e-05
  second_moment_m4: null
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
messenger_support_stiffness_N_m: 10000000.0
steady_arm:
  mass_kg: 1.5330800686205175
  stiffness_N_m: 971.808526427675
  hold: design_height
presag_m: 0.0
stagger_m: 0.2
stitch_wire: null
point_masses: []
worn_sections: []
irregularity: null
last_anchor_height_m: 0.0
