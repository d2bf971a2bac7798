# Lee & Park, Table 1: the 3-mass pantograph of the seed paper, fitted to a measured receptance.
# Spring and damper i sit below mass i (K3 = 0: the lower frame has no spring to ground).
name: Lee-Park 3-DOF pantograph (Table 1)
masses_kg: [6.0, 12.0, 10.0]             # M1 upper (head), M2 middle, M3 lower
stiffnesses_N_m: [12340.0, 13600.0, 0.0] # K1, K2, K3
dampings_Ns_m: [30.0, 0.0, 64.9]         # C1, C2, C3
static_force_N: 145.0
static_force_mass: 2                     # on M3
