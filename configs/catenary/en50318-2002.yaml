# EN 50318:2002 reference catenary, as reported across the literature that cites the standard
# (see ../shared/reference/en50318-reference-model.md). SI units throughout.
name: EN 50318:2002 reference catenary
n_spans: 10
span_length_m: 60.0
encumbrance_m: 1.2
contact_wire:
  tension_N: 20000.0
  line_density_kg_m: 1.35
  bending_stiffness_Nm2: 195.0
messenger_wire:
  tension_N: 16000.0
  line_density_kg_m: 1.07
  bending_stiffness_Nm2: 131.7
dropper_positions_m: [5.0, 10.5, 17.0, 23.5, 30.0, 36.5, 43.0, 49.5, 55.0]
dropper_stiffness_N_m: 100000.0     # in tension; 0 in compression
dropper_line_density_kg_m: 0.117    # half lumped at each end
contact_clamp_mass_kg: 0.195
messenger_clamp_mass_kg: 0.165
messenger_support_stiffness_N_m: 1.0e7
steady_arm:
  mass_kg: 1.0
  stiffness_N_m: 300.0
  hold: design_height               # preloaded: wire at design height in the static state
presag_m: 0.0                        # contact wire level at every dropper and support
stagger_m: 0.2
