"""How a batch's lanes are laid out in the compiled kernels' vectors, and what a step of each
layout costs: shared by the fast solver (:mod:`pantocli.solve.fast`) and the study runner's batch
planning (:func:`pantocli.study.runner.plan_batches`), which must not load numba to plan."""

from __future__ import annotations

LANES = 16  # lanes per group of a big batch: two AVX-512 vectors of 8 (simd._HALF)

# The cost of one step of a batch by its lanes per group, against a group of 8 (the seed line, 8
# pantograph variants on one factorisation; one core of this machine, per batch-step: 1 lane 127 -
# 186 us, 2 lanes 149 - 156, 4 lanes 139 - 194, 8 lanes 188 - 231, 16 lanes 277 - 362, three rounds
# in turn). What :func:`pantocli.study.runner.plan_batches` weighs its batch sizes by: a batch of 9
# runs costs about as much as one of 16, and two of 8 more than one of 16.
LANE_COST = {1: 0.65, 2: 0.8, 4: 0.85, 8: 1.0, 16: 1.55}


def lane_layout(n_lanes: int) -> tuple[int, int]:
    """Groups G and lanes per group L of a batch: a single run is one scalar lane (L = 1); 2, 3-4
    and 5-8 lanes take one vector of 2, 4 or 8; more go in groups of 16 (a pair of 8-vectors), the
    last one padded with copies of the first lane."""
    if n_lanes <= 2:
        return 1, n_lanes
    if n_lanes <= 4:
        return 1, 4
    if n_lanes <= 8:
        return 1, 8
    return -(-n_lanes // LANES), LANES


def batch_cost(n_lanes: int) -> float:
    """The relative cost of a step of a batch of ``n_lanes`` (:data:`LANE_COST`; padding included)."""
    G, L = lane_layout(n_lanes)
    return G * LANE_COST[L]
