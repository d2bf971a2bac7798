# EN 50318:2002 reference pantograph (2 masses), see ../shared/reference/en50318-reference-model.md
name: EN 50318:2002 reference pantograph
masses_kg: [7.2, 15.0]            # head, frame
stiffnesses_N_m: [4200.0, 50.0]   # head-frame, frame-ground (preloaded: F0 is the static contact force at design height)
dampings_Ns_m: [10.0, 90.0]
static_force_N: 120.0
static_force_mass: 1              # on the frame
