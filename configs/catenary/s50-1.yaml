# Korean high-speed line s50-1 as in Lee & Park (seed paper), Table 2 and section 2.2.
# From the paper: 10 spans of 50 m, wire tensions 20 kN (contact) / 14 kN (messenger), the wires'
# areas, Young's moduli and line densities (Table 2), stagger +/- 200 mm.
# NOT in the paper -- assumptions, chosen as for a real 50 m-span high-speed simple catenary and
# modelled as in the EN 50318 reference case (../shared/reference/en50318-reference-model.md):
#   - encumbrance 1.4 m (usual system height of 300 km/h simple catenaries);
#   - 5 droppers per span, 5 m from the supports and about 10 m apart (spacing of 50 m-span
#     high-speed lines; droppers at every 10 m are common practice);
#   - pre-sag 0: level contact wire, as in the EN 50318 case (high-speed lines run level or with
#     a small pre-sag; a level wire makes the comparison with the EN case direct);
#   - dropper stiffness, dropper and clamp masses, messenger support and steady arm (1 kg, 300 N/m,
#     preloaded to hold the wire at design height) copied from the EN 50318 reference model;
#   - bending stiffness from E and a solid round section of the given area (I = A^2 / (4 pi)).
# Not calibrated against Table 3: every value above is a plain engineering choice.
name: s50-1 (Lee & Park, Korean high-speed line)
n_spans: 10
span_length_m: 50.0
encumbrance_m: 1.4
contact_wire:
  tension_N: 20000.0
  line_density_kg_m: 1.334
  youngs_modulus_Pa: 1.8e11
  area_m2: 1.5e-4
messenger_wire:
  tension_N: 14000.0
  line_density_kg_m: 0.605
  youngs_modulus_Pa: 1.1e11
  area_m2: 6.549e-5
dropper_positions_m: [5.0, 15.0, 25.0, 35.0, 45.0]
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
stagger_m: 0.2
