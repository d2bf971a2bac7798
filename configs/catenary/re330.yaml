# A stitched high-speed catenary after DB's Re330 (German high-speed lines, design speed 330 km/h).
# Published (DB's data for the Ebensfeld - Erfurt line, as given by the VDE 8 project): contact wire
# tension 27 kN, messenger 21 kN, stitch wires at the supports, system height 1.8 m on open track,
# contact wire height 5.30 m (not needed here).
# From the wires' standard sections (stated, not quoted from DB): contact wire CuMg AC-120
# (EN 50149: 120 mm^2, 1.082 kg/m, E = 1.2e11 Pa), messenger Bz II 120 mm^2 (about 1.07 kg/m,
# E = 1.0e11 Pa as a stranded wire's effective value), stitch wire Bz II 35 mm^2 (about 0.31 kg/m).
# Assumptions (each a plain engineering choice, not DB's drawing):
#   - spans of 65 m (the longest Re330 span on open track) and a level contact wire (no pre-sag);
#   - six droppers per span, the first 9 m from the support, then every 9.4 m;
#   - stitch wire 18 m long (clamped to the messenger 9 m either side of the support, where the
#     first droppers are), tension 3.5 kN, one stitch dropper 4.5 m either side of the support
#     (14 - 18 m and 3 - 3.5 kN are the usual range: Chen et al. 2025, shared/design/real-lines.md);
#   - droppers, clamps, messenger supports and steady arms as in the EN 50318 reference model
#     (../shared/reference/en50318-reference-model.md), stagger +/- 0.3 m;
#   - bending stiffness from E and a solid round section of the given area (I = A^2 / (4 pi)).
# Not calibrated against any measurement.
name: Re330 (stitched, after DB)
n_spans: 13
span_length_m: 65.0
encumbrance_m: 1.8
contact_wire:
  tension_N: 27000.0
  line_density_kg_m: 1.082
  youngs_modulus_Pa: 1.2e11
  area_m2: 1.2e-4
messenger_wire:
  tension_N: 21000.0
  line_density_kg_m: 1.07
  youngs_modulus_Pa: 1.0e11
  area_m2: 1.2e-4
dropper_positions_m: [9.0, 18.4, 27.8, 37.2, 46.6, 56.0]
dropper_stiffness_N_m: 100000.0
dropper_line_density_kg_m: 0.117
contact_clamp_mass_kg: 0.195
messenger_clamp_mass_kg: 0.165
messenger_support_stiffness_N_m: 1.0e7
steady_arm:
  mass_kg: 1.0
  stiffness_N_m: 300.0
  hold: design_height
presag_m: 0.0
stagger_m: 0.3
stitch_wire:
  length_m: 18.0
  tension_N: 3500.0
  line_density_kg_m: 0.31
  youngs_modulus_Pa: 1.0e11
  area_m2: 3.5e-5
  dropper_positions_m: [-4.5, 4.5]
