"""The reference solver: plain SciPy, one sparse solve per active-set iteration.

This is the solver a reviewer checks the physics in; the fast solver must agree with it. Each step
assembles ``A + (1 - alpha)[sum_slack -kd d d^T + sum_contact kc g g^T]`` and solves it with
``spsolve`` until the active set repeats.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse.linalg as spla

from pantocli.errors import ConvergenceError
from pantocli.model.system import System
from pantocli.solve.common import (
    MAX_ACTIVE_SET_ITERATIONS,
    Integrator,
    SimulationResult,
    contact_matrix,
    dropper_vectors,
    nonlinear_force,
    per_wire,
    static_state,
    time_grid,
    wire_heights,
)


def simulate_reference(system: System) -> SimulationResult:
    """Integrate the system in time from its static start; see :mod:`pantocli.solve.common`."""
    run = system.config.run
    if run.moving_window is not None:
        raise ValueError("simulate_reference: run.moving_window is the fast solver's (pantocli.simulation."
                         "check_solver refuses it up front)")
    it = Integrator.from_run(run.integrator, run.hht_alpha, run.time_step_s)
    M, C, K, f = system.block_matrices()
    A = (it.a0 * M + it.w1 * (it.a1 * C + K)).tocsr()
    D = dropper_vectors(system)
    kd, kc, e0 = system.cat.dropper_k_N_m, system.contact_stiffness_N_m, system.cat.dropper_e0_m

    t = time_grid(system)
    x = system.positions_m(t)
    n_t, n_p = x.shape
    heads = [system.head_index(p) for p in range(n_p)]
    ks = system.recorded_supports
    sup = system.cat.support_c[ks]
    nc = system.n_contacts
    force = np.zeros((n_t, nc))
    pen = np.zeros((n_t, nc))
    head = np.zeros((n_t, n_p))
    sup_h = np.zeros((n_t, len(sup)))

    u = static_state(system)
    v = np.zeros_like(u)
    a = np.zeros_like(u)
    G = contact_matrix(system, x[0])
    gap = system.contact_gap_m(x)                  # (n_t, n_contacts) running surface's offset under each head
    f_nl, e, delta = nonlinear_force(system, D, G, u, gap[0])
    r = C @ v + K @ u + f_nl - f
    slack, contact = e < 0, delta > 0
    iterations = 0

    def record(n: int, u, delta) -> None:
        force[n] = kc * np.maximum(delta, 0.0)
        pen[n] = delta
        head[n] = u[heads]
        sup_h[n] = np.where(sup >= 0, u[np.maximum(sup, 0)], 0.0)

    record(0, u, delta)
    t_loop = time.perf_counter()
    for n in range(1, n_t):
        b = (M @ (it.a0 * u + it.a2 * v + it.a3 * a) + it.w1 * (C @ (it.a1 * u + it.c4 * v + it.c5 * a))
             + it.w1 * f - it.alpha * r)
        G = contact_matrix(system, x[n])
        for _ in range(MAX_ACTIVE_SET_ITERATIONS):
            iterations += 1
            Ds, Gc = D[np.flatnonzero(slack)], G[np.flatnonzero(contact)]
            A_s = (A + it.w1 * (-kd * (Ds.T @ Ds) + kc * (Gc.T @ Gc))).tocsc()
            u_new = spla.spsolve(A_s, b + it.w1 * (Ds.T @ (kd * e0[slack]) + Gc.T @ (kc * gap[n][contact])))
            e = e0 + D @ u_new
            delta = G @ u_new - gap[n]
            new_slack, new_contact = e < 0, delta > 0
            if np.array_equal(new_slack, slack) and np.array_equal(new_contact, contact):
                break
            slack, contact = new_slack, new_contact
        else:
            raise ConvergenceError(f"reference solver: active set did not settle at t = {t[n]:.4f} s")
        a_new = it.a0 * (u_new - u) - it.a2 * v - it.a3 * a
        v = v + it.dt * ((1 - it.gamma) * a + it.gamma * a_new)
        u, a = u_new, a_new
        if it.alpha:
            f_nl = D.T @ (-kd * np.minimum(e, 0.0)) + G.T @ (kc * np.maximum(delta, 0.0))
            r = C @ v + K @ u + f_nl - f
        record(n, u, delta)

    loop_s = time.perf_counter() - t_loop
    return SimulationResult(
        speed_m_s=system.speed_m_s, t_s=t, position_m=x, head_displacement_m=head,
        support_height_m=sup_h, support_x_m=system.cat.mesh.x_m[system.cat.mesh.support_nodes][ks],
        active_set_iterations=iterations, solver="reference", loop_time_s=loop_s,
        **per_wire(system, force, wire_heights(system, x, head, pen, gap)),
    )
