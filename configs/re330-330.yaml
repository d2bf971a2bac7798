# The stitched Re330 line (configs/catenary/re330.yaml) at its design speed, 330 km/h, with the
# seed paper's pantograph (Lee & Park, Table 1), run as the seed case is: 13 spans, the pantograph
# starting at the second support, statistics over spans 9-10 (7 spans after the start, 3 before the
# far anchor). The stitch wires' unknowns couple nodes 18 m apart, so the matrices are not banded:
# the fast solver runs this line in its renumbered-band form (same equations, about 4x slower per step).
name: re330-330
catenary: re330
pantograph: lee-park-3dof
run:
  speeds_km_h: [330.0]
  element_length_m: 0.25
  time_step_s: 0.001
  integrator: newmark
  contact_stiffness_N_m: 50000.0
  rayleigh_mass_1_s: 0.0125
  rayleigh_stiffness_s: 1.0e-4
  window_spans: [9, 10]
  filter_cutoff_Hz: 20.0
  filter_order: 6
  start_position_m: 65.0
