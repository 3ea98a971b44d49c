"""The ``fast`` engine: many lanes of the closed loops, compiled with numba.

A lane is one (controller, case, realisation). One control step (MODEL.md S10) is the
diagram of ``diagrams.loops`` compiled: the shared part (sensors, reference and outer
loop, then allocation and plant) calls the very same block kernels as the python-control
blocks, and between them the controller's compiled law step (``registry.Controller``)
turns ``nu`` into the wrench. The lane state is laid out exactly like the python-control
loop's (``loop.syslist`` order, each block's states), so the two engines can be compared
state for state; the layout is read off the loop, never kept by hand.

Lanes are grouped by controller and each group is stepped by a kernel specialised for
its law: a small module generated from ``_ENGINE_TEMPLATE`` that imports the law step
(numba caches compiled code per source file, and a generated file per law keeps the
on-disk cache valid for every registered law; its text carries a digest of the sources
it compiles, so editing a law or a block recompiles it). Adding a controller needs no
edit here.

``run_lanes`` steps all lanes through the horizon in chunks: wind and noise are streamed
per realisation (common random numbers: every controller's lane of one realisation reads
the same chunk), the S12 metric sums and the rotor-input sums (``metrics.accumulate_step``,
``metrics.accumulate_vehicle_step``) are accumulated while stepping, ``RMS_dw`` is summed
for every pair (reference controller, other controller) of a realisation, and full
trajectories are kept only for the lanes that ask for them. What does not depend on the
lane is done once per step: the reference of the chunk (``reference_chunk``, the same
kernel at the same ``t_k``) is read by every lane. The reference controller's group steps
each chunk first and keeps its lanes' wrench; the other lanes of the realisation add their
``RMS_dw`` terms while they step. The next chunk of wind and noise is drawn, in slices of
the realisations on the engine's threads, while the (nogil) kernels step this one. A chunk
is ``DEFAULT_CHUNK``
steps, shorter when its buffers would exceed ``CHUNK_BYTES`` (``chunk_steps``), so memory
does not grow with lanes x steps. A lane whose state turns
non-finite or leaves the 100 m box is stopped and marked diverged; the others go on.

On the paper's vehicle a law's lanes step in blocks of ``lanes.LANE_BLOCK``, one vector
loop over the block's lanes (``diagrams.block_engine``) that calls the step functions
below on lane views (``paper_sense_and_track``, ``paper_allocate_and_fly``,
``accumulate_metrics``, ``divergence_sum``): the same numbers, bit for bit, several lanes
per instruction. ``run_lanes(..., lane_blocks=False)`` steps lane by lane.

The realistic-vehicle options (``Settings.vehicle``, MODEL.md S16) live in the shared
step, as in ``diagrams.loops``: the IMU (paper or specific force, then its delay line and
the conversion ``a = R f - g e3``), the laws' applied wrench from the rotor-speed
feedback, the allocation (``F^-1 w`` or ``box_allocate``), the command delay line and the
rotors (``rotor_step``, the model's ``rotor_model_step``). Their states follow the
plant's in the lane state (the loop's order); the delay lines are shift registers,
oldest sample first, like ``blocks.vehicle.delay_line``. With every option off the step
runs today's code path, operation for operation.
"""

from __future__ import annotations

import functools
import itertools
import math
import time
from collections import namedtuple
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numba
import numpy as np
from numba import njit

from indindo.blocks.allocation import allocation_inverse, allocation_matrix, matvec
from indindo.blocks.exogenous import ExogenousBatch, realisation_key
from indindo.blocks.parameters import Case, Settings
from indindo.blocks.plant import (N_HELD, N_STATE, RigidBody, plant_step,
                                  translational_acceleration)
from indindo.blocks.reference import lissajous, reference_arrays
from indindo.blocks.rotors import (BoxAllocator, box_allocate, rotor_constants, rotor_input,
                                   rotor_model_step, rotor_step)
from indindo.blocks.sensors import imu_measure, specific_force_measure, world_acceleration
from indindo.blocks.tracking import gain_arrays, tracking_law
from indindo.blocks.vehicle import ROTOR_FEEDBACKS

from . import block_engine, registry
from .codegen import exec_generated, source_digest, write_generated
from .lanes import LANE_BLOCK
from .loops import (REALISATION_SAMPLES, VEHICLE_BLOCKS, build_chain, first_sample_rows,
                    loop_outputs, make_loop, shared_sources, vehicle_blocks)
from .metrics import (N_SUMS, N_VEHICLE_SUMS, accumulate_step, accumulate_vehicle_step,
                      demanded_input, metrics_of_runs, rotor_box, vehicle_metrics_of_runs,
                      wrench_difference_sq)
from .registry import (N_COMMON, S_ACC, S_ACC_MEAS, S_EP, S_ER, S_NU, S_OMEGA, S_OMEGA_FB,
                       S_OMEGA_MEAS, S_OWN, S_P, S_R, S_U, S_V, S_VEHICLE, S_W,
                       S_W_APPLIED, ConstantState, Controller, FirstSample)
from .simulate import DIVERGENCE_RADIUS, Run

N_EXO = 15        # v_wind (3), d_ext (6), n_acc (3), n_gyro (3)
#: steps per chunk of streamed wind and noise, unless the buffers would exceed CHUNK_BYTES
DEFAULT_CHUNK = 2000
#: bound of the per-chunk buffers of ``run_lanes`` [bytes] (``chunk_steps``)
CHUNK_BYTES = 2**27
#: floats per step ``ExogenousBatch.take_into`` allocates while it draws (the wind's normals)
DRAW_FLOATS = 3

# ---- the plant block's own states (blocks.plant): body, then what it holds over a step
W_HELD, WIND_HELD, DEXT_HELD = N_STATE, N_STATE + 6, N_STATE + 9
N_PLANT = N_STATE + N_HELD

#: Parameters shared by every lane of a batch (one ``Settings``); after ``F_inv`` the
#: vehicle options (S16): flags, box-allocation constants, delays in samples, rotor
#: constants ``(phi, m1, m2, tau/Ts)`` of the true (row 0) and the modelled (row 1)
#: rotors, the feedback code (index in ``ROTOR_FEEDBACKS``), the lane-state offsets of the
#: vehicle blocks (-1 when absent), and the box of the rotor-input metrics
#: (``metrics.rotor_box``: the limits in force, else the reference box).
Shared = namedtuple("Shared", "noisy_feedback sample_time gravity gains reference r_cp F F_inv "
                              "vehicle limits box_A box_weights box_lower box_upper "
                              "specific_force d_imu d_cmd dynamics feedback rotor "
                              "o_acc_delay o_gyro_delay o_cmd o_rotors o_model o_memory "
                              "metric_lower metric_upper metric_u_max")
#: box-allocation scratch per lane: ``work`` rows and ``status`` entries of ``box_allocate``
BOX_WORK, BOX_STATUS = 10, 12
#: Per-lane arrays: controller index (registry order), true plant, sensor biases.
Lanes = namedtuple("Lanes", "controller mass inertia inertia_inv drag bias_acc bias_gyro")


def shared_parameters(settings: Settings) -> Shared:
    """Pack the settings into the compiled step's shared parameters."""
    Ts = settings.sample_time
    F = allocation_matrix(settings.platform)
    vehicle = settings.vehicle
    offsets = vehicle_offsets(settings)
    metric_box = rotor_box(settings)
    if vehicle.rotor_limits is not None:
        box = BoxAllocator(settings.platform, vehicle.rotor_limits)
        box_A, box_w, box_lo, box_hi = box.A, box.weights, box.lower, box.upper
    else:
        box_A, box_w, box_lo, box_hi = np.zeros((6, 6)), np.ones(6), np.zeros(6), np.zeros(6)
    dynamics = vehicle.rotor_dynamics
    rotor = np.ones((2, 4))
    feedback = 0
    if dynamics is not None:
        rotor[0] = rotor_constants(dynamics.time_constant, Ts)
        rotor[1] = rotor_constants(dynamics.model_time_constant, Ts)
        feedback = ROTOR_FEEDBACKS.index(dynamics.feedback)
    return Shared(
        noisy_feedback=bool(settings.options.noisy_state_feedback),
        sample_time=float(Ts), gravity=float(settings.platform.gravity),
        gains=np.array(gain_arrays(settings.gains)),
        reference=np.array(reference_arrays(settings.reference)),
        r_cp=np.asarray(settings.options.center_of_pressure, dtype=float),
        F=F, F_inv=allocation_inverse(F),
        vehicle=not vehicle.is_paper_model, limits=vehicle.rotor_limits is not None,
        box_A=np.ascontiguousarray(box_A), box_weights=np.ascontiguousarray(box_w),
        box_lower=np.ascontiguousarray(box_lo), box_upper=np.ascontiguousarray(box_hi),
        specific_force=bool(vehicle.specific_force),
        d_imu=int(vehicle.latency.imu_samples), d_cmd=int(vehicle.latency.command_samples),
        dynamics=dynamics is not None, feedback=feedback, rotor=rotor,
        o_acc_delay=offsets.get("imu_acc_delay", -1),
        o_gyro_delay=offsets.get("imu_gyro_delay", -1),
        o_cmd=offsets.get("command_delay", -1), o_rotors=offsets.get("rotors", -1),
        o_model=offsets.get("rotor_model", -1), o_memory=offsets.get("command_memory", -1),
        metric_lower=metric_box.lower, metric_upper=metric_box.upper,
        metric_u_max=metric_box.u_max)


def vehicle_offsets(settings: Settings) -> dict[str, int]:
    """Lane-state offset of each vehicle block with states (S16), read off
    ``loops.vehicle_blocks``: they follow the plant, in that order."""
    return dict(_vehicle_offsets(settings))


@functools.lru_cache(maxsize=None)
def _vehicle_offsets(settings: Settings) -> tuple[tuple[str, int], ...]:
    offsets, offset = [], N_PLANT
    for block, _ in vehicle_blocks(settings)[0]:
        if block.nstates:
            offsets.append((block.name, offset))
            offset += block.nstates
    return tuple(offsets)


def lane_parameters(controllers: Sequence[str], cases: Sequence[Case],
                    settings: Settings) -> Lanes:
    """Per-lane arrays for the given (controller, case) pairs."""
    n = len(controllers)
    lanes = Lanes(np.zeros(n, np.int64), np.zeros(n), np.zeros((n, 3, 3)), np.zeros((n, 3, 3)),
                  np.zeros(n), np.zeros(n), np.zeros(n))
    order = registry.keys()
    index = {}
    for controller in controllers:
        if controller not in index:
            registry.get(controller)
            index[controller] = order.index(controller)
    lanes.controller[:] = [index[controller] for controller in controllers]
    # the lanes of each case, its arrays computed once (by identity: hashing a case, nested
    # frozen dataclasses, once per lane would cost more than the rest)
    of_case: dict[int, tuple[Case, list[int]]] = {}
    for i, case in enumerate(cases):
        of_case.setdefault(id(case), (case, []))[1].append(i)
    for case, rows in of_case.values():
        mass, J, J_inv, drag, _, _ = RigidBody.from_case(settings.platform, case,
                                                         settings.options).arrays()
        lanes.mass[rows], lanes.inertia[rows], lanes.inertia_inv[rows] = mass, J, J_inv
        lanes.drag[rows] = drag
        lanes.bias_acc[rows], lanes.bias_gyro[rows] = case.sensor.bias_acc, case.sensor.bias_gyro
    return lanes


# ---------------------------------------------------------------- the shared step
@njit(cache=True, nogil=True, error_model="numpy", inline="always", _nrt=False)
def delay_shift(x, x_next, offset, n, d, new, out):
    """A delay line of ``d >= 1`` samples of ``n`` channels at ``x[offset:offset + d n]``
    (oldest first, as ``blocks.vehicle.delay_line``): ``out`` the oldest, then shift and
    append ``new`` in ``x_next``."""
    for i in range(n):
        out[i] = x[offset + i]
    for i in range(n * (d - 1)):
        x_next[offset + i] = x[offset + n + i]
    for i in range(n):
        x_next[offset + n * (d - 1) + i] = new[i]


@njit(cache=True, nogil=True, error_model="numpy", inline="always", _nrt=False)
def vehicle_sense(x, exo, acc, bias_acc, bias_gyro, c, x_next, y):
    """The IMU under the vehicle options (S16): raw measurement (paper or specific force),
    its delay line, then ``a = R f - g e3`` with the attitude of step k; the laws' applied
    wrench from the rotor-speed feedback."""
    body = x[0:N_STATE]
    raw = y[S_VEHICLE:S_VEHICLE + 6]
    if c.specific_force:
        specific_force_measure(acc, body[6:15], body[15:18], exo[9:12], exo[12:15], bias_acc,
                               bias_gyro, c.gravity, raw[0:3], raw[3:6])
    else:
        imu_measure(acc, body[15:18], exo[9:12], exo[12:15], bias_acc, bias_gyro, raw[0:3],
                    raw[3:6])
    meas = y[S_VEHICLE + 6:S_VEHICLE + 12]
    if c.d_imu > 0:
        delay_shift(x, x_next, c.o_acc_delay, 3, c.d_imu, raw[0:3], meas[0:3])
        delay_shift(x, x_next, c.o_gyro_delay, 3, c.d_imu, raw[3:6], meas[3:6])
    else:
        for i in range(6):
            meas[i] = raw[i]
    if c.specific_force:
        a0, a1, a2 = world_acceleration(body, meas[0], meas[1], meas[2], c.gravity, 6)
        y[S_ACC_MEAS] = a0
        y[S_ACC_MEAS + 1] = a1
        y[S_ACC_MEAS + 2] = a2
    else:
        for i in range(3):
            y[S_ACC_MEAS + i] = meas[i]
    for i in range(3):
        y[S_OMEGA_MEAS + i] = meas[3 + i]
    w_applied = y[S_W_APPLIED:S_W_APPLIED + 6]
    if c.dynamics:
        u_fb = y[S_VEHICLE + 18:S_VEHICLE + 24]
        if c.feedback == 0:      # measured: the rotor state at t_k
            rotor_input(x[c.o_rotors:c.o_rotors + 6], u_fb)
        elif c.feedback == 1:    # modelled: the controller's rotor model at t_k
            rotor_input(x[c.o_model:c.o_model + 6], u_fb)
        else:                    # commanded: u_k-1
            for i in range(6):
                u_fb[i] = x[c.o_memory + i]
        matvec(c.F, u_fb, w_applied)
    else:
        for i in range(6):
            w_applied[i] = x[W_HELD + i]


@njit(cache=True, nogil=True, error_model="numpy", inline="always", _nrt=False)
def track(ref, x, noisy_feedback, gains, y):
    """S10 step 2: the state at ``t_k`` and the fed-back rate as signals, then the outer
    loop on the reference ``ref`` (24,) with the gains ``(K_p, K_v, K_R, K_Omega)`` (4, 3)."""
    for i in range(N_STATE):
        y[S_P + i] = x[i]
    for i in range(3):
        # both read, then a choice of value: no branch around a load, so the lanes of a
        # block (diagrams.block_engine) stay one vector
        measured, true = y[S_OMEGA_MEAS + i], y[S_OMEGA + i]
        y[S_OMEGA_FB + i] = measured if noisy_feedback else true
    tracking_law(y[S_P:S_P + 3], y[S_V:S_V + 3], y[S_R:S_R + 9],
                 y[S_OMEGA_FB:S_OMEGA_FB + 3], ref, gains[0], gains[1], gains[2], gains[3],
                 y[S_NU:S_NU + 6], y[S_EP:S_EP + 3], y[S_ER:S_ER + 3])


@njit(cache=True, nogil=True, error_model="numpy", inline="always", _nrt=False)
def paper_sense_and_track(ref, x, exo, mass, drag, bias_acc, bias_gyro, gravity,
                          noisy_feedback, gains, y):
    """S10 steps 1-2 on the paper's vehicle: IMU from ``x_k`` and the held inputs, the
    wrench held over the last step as a signal of step k, outer loop (``track``)."""
    acc = y[S_ACC:S_ACC + 3]
    translational_acceleration(x[0:N_STATE], x[W_HELD:W_HELD + 3], x[WIND_HELD:WIND_HELD + 3],
                               x[DEXT_HELD:DEXT_HELD + 6], mass, drag, gravity, acc)
    imu_measure(acc, x[15:18], exo[9:12], exo[12:15], bias_acc, bias_gyro,
                y[S_ACC_MEAS:S_ACC_MEAS + 3], y[S_OMEGA_MEAS:S_OMEGA_MEAS + 3])
    for i in range(6):
        y[S_W_APPLIED + i] = x[W_HELD + i]
    track(ref, x, noisy_feedback, gains, y)


@njit(cache=True, nogil=True, error_model="numpy", inline="always", _nrt=False)
def sense_and_track(ref, x, exo, mass, drag, bias_acc, bias_gyro, c, x_next, y):
    """S10 steps 1-2: IMU from ``x_k`` and the held inputs, outer loop on the reference.

    ``ref`` is the reference block's (24,) output at ``t_k`` (``reference_chunk``: the
    same for every lane, computed once per step). Fills the shared signals of ``y``
    (``registry.S_*``): state, applied wrench, IMU, fed-back rate, ``nu``, ``e_p``,
    ``e_R``; with the vehicle options, also the next state of the IMU delay lines in
    ``x_next``.
    """
    if c.vehicle:
        acc = y[S_ACC:S_ACC + 3]
        translational_acceleration(x[0:N_STATE], x[W_HELD:W_HELD + 3],
                                   x[WIND_HELD:WIND_HELD + 3], x[DEXT_HELD:DEXT_HELD + 6],
                                   mass, drag, c.gravity, acc)
        vehicle_sense(x, exo, acc, bias_acc, bias_gyro, c, x_next, y)
        track(ref, x, c.noisy_feedback, c.gains, y)
    else:
        paper_sense_and_track(ref, x, exo, mass, drag, bias_acc, bias_gyro, c.gravity,
                              c.noisy_feedback, c.gains, y)


@njit(cache=True, nogil=True, error_model="numpy", inline="always", _nrt=False)
def vehicle_actuate(x, c, box_work, box_status, x_next, y):
    """Allocation, command delay and rotors under the vehicle options (S16); writes the
    wrench the plant holds over the step into ``x_next``."""
    w = y[S_W:S_W + 6]
    u = y[S_U:S_U + 6]
    if c.limits:
        box_allocate(c.F_inv, c.box_A, c.box_weights, c.box_lower, c.box_upper, w, u,
                     box_work, box_status)
    else:
        matvec(c.F_inv, w, u)
    command = y[S_VEHICLE + 12:S_VEHICLE + 18]
    if c.d_cmd > 0:
        delay_shift(x, x_next, c.o_cmd, 6, c.d_cmd, u, command)
    else:
        for i in range(6):
            command[i] = u[i]
    w_applied = x_next[W_HELD:W_HELD + 6]
    if c.dynamics:
        u_mean = y[S_VEHICLE + 18:S_VEHICLE + 24]
        o = c.o_rotors
        k = c.rotor
        rotor_step(x[o:o + 6], command, k[0, 0], k[0, 1], k[0, 2], k[0, 3], x_next[o:o + 6],
                   u_mean)
        if c.feedback == 1:
            o = c.o_model
            rotor_model_step(x[o:o + 6], command, k[1, 0], k[1, 1], k[1, 2], k[1, 3],
                             x_next[o:o + 6], y[S_VEHICLE:S_VEHICLE + 6])
        elif c.feedback == 2:
            for i in range(6):
                x_next[c.o_memory + i] = u[i]
        matvec(c.F, u_mean, w_applied)
    else:
        matvec(c.F, command, w_applied)


@njit(cache=True, nogil=True, error_model="numpy", inline="always", _nrt=False)
def fly(x, exo, mass, inertia, inertia_inv, drag, r_cp, gravity, sample_time, work, x_next):
    """S10 step 5: the plant step under the wrench ``x_next[W_HELD:]``, and the wind and
    external wrench it held."""
    plant_step(x[0:N_STATE], x_next[W_HELD:W_HELD + 6], exo[0:3], exo[3:9], mass, inertia,
               inertia_inv, drag, r_cp, gravity, sample_time, work, x_next[0:N_STATE])
    for i in range(3):
        x_next[WIND_HELD + i] = exo[i]
    for i in range(6):
        x_next[DEXT_HELD + i] = exo[3 + i]


@njit(cache=True, nogil=True, error_model="numpy", inline="always", _nrt=False)
def paper_allocate_and_fly(x, exo, mass, inertia, inertia_inv, drag, F_inv, F, r_cp, gravity,
                           sample_time, work, x_next, y):
    """S10 steps 4-5 on the paper's vehicle: ``u = F^-1 w``, applied wrench ``F u``, plant
    step (``fly``)."""
    matvec(F_inv, y[S_W:S_W + 6], y[S_U:S_U + 6])
    matvec(F, y[S_U:S_U + 6], x_next[W_HELD:W_HELD + 6])
    fly(x, exo, mass, inertia, inertia_inv, drag, r_cp, gravity, sample_time, work, x_next)


@njit(cache=True, nogil=True, error_model="numpy", inline="always", _nrt=False)
def allocate_and_fly(x, exo, mass, inertia, inertia_inv, drag, c, work, box_work, box_status,
                     x_next, y):
    """S10 steps 4-5: ``u = F^-1 w``, applied wrench ``F u``, plant step, held inputs
    (with the vehicle options: ``vehicle_actuate``)."""
    if c.vehicle:
        vehicle_actuate(x, c, box_work, box_status, x_next, y)
        fly(x, exo, mass, inertia, inertia_inv, drag, c.r_cp, c.gravity, c.sample_time, work,
            x_next)
    else:
        paper_allocate_and_fly(x, exo, mass, inertia, inertia_inv, drag, c.F_inv, c.F, c.r_cp,
                               c.gravity, c.sample_time, work, x_next, y)


@njit(cache=True, nogil=True, error_model="numpy", inline="always", _nrt=False)
def accumulate_metrics(k, k_ss, c, y, u_dem, sums):
    """Add step k to the lane's metric sums ``sums``: the S12 sums, then the rotor-input
    sums (``metrics``) of the demand ``u_dem`` and the applied input ``y[S_U:]``."""
    w = y[S_W:S_W + 6]
    accumulate_step(sums, k, k_ss, y[S_EP:S_EP + 3], y[S_ER:S_ER + 3], w)
    accumulate_vehicle_step(sums[N_SUMS:], k, k_ss, w, u_dem, y[S_U:S_U + 6], c.metric_lower,
                            c.metric_upper, c.metric_u_max, c.limits)


@njit(cache=True, nogil=True, error_model="numpy", inline="always", _nrt=False)
def accumulate_lane(k, k_ss, c, y, work, sums):
    """``accumulate_metrics`` with the demand ``F^-1 w``: the allocation's own ``u`` when
    the limits are off (the same numbers), else computed into ``work`` (scratch: the
    plant's, free again after its step)."""
    if c.limits:
        u_dem = work[0, 0:6]
        demanded_input(c.F_inv, y[S_W:S_W + 6], u_dem)
        accumulate_metrics(k, k_ss, c, y, u_dem, sums)
    else:
        accumulate_metrics(k, k_ss, c, y, y[S_U:S_U + 6], sums)


@njit(cache=True, nogil=True, error_model="numpy", inline="always", _nrt=False)
def divergence_sum(x_next, n_states, y):
    """The sum of the next state and the wrench: not finite when one of them is not."""
    s = 0.0
    for i in range(n_states):
        s += x_next[i]
    for i in range(6):
        s += y[S_W + i]
    return s


@njit(cache=True, nogil=True, error_model="numpy", inline="always", _nrt=False)
def keep_wrench(j, y, w_slot, w_chunk):
    """The lane's wrench of chunk step j into ``w_chunk[w_slot, j]`` (``w_slot >= 0``)."""
    for i in range(6):
        w_chunk[w_slot, j, i] = y[S_W + i]


@njit(cache=True, nogil=True, error_model="numpy", inline="always", _nrt=False)
def record_step(k, n_own, y, slot, record_every, records):
    """The lane's signals of step k into its record ``slot`` (``>= 0``), every
    ``record_every``-th step."""
    if slot >= 0 and k % record_every == 0:
        row = k // record_every
        for i in range(N_COMMON):
            records[slot, row, i] = y[i]
        for i in range(n_own):
            records[slot, row, N_COMMON + i] = y[S_OWN + i]


@njit(cache=True, nogil=True, error_model="numpy", inline="always", _nrt=False)
def pair_and_record(k, j, n_own, y, ref_slot, pair, w_ref, pair_sums, slot, record_every,
                    records):
    """``RMS_dw`` sums and recording of step k (chunk step j).

    A reference lane (``ref_slot >= 0``) keeps its wrench of the chunk in
    ``w_ref[ref_slot]``; the other lane of pair ``pair >= 0`` adds ``|w_ref - w|^2`` to
    ``pair_sums[pair]`` (its reference lane stepped the chunk before it).
    """
    if pair >= 0:
        pair_sums[pair] += wrench_difference_sq(w_ref[ref_slot, j], y[S_W:S_W + 6])
    elif ref_slot >= 0:
        keep_wrench(j, y, ref_slot, w_ref)
    record_step(k, n_own, y, slot, record_every, records)


@njit(cache=True, nogil=True, error_model="numpy", _nrt=False)
def chunk_pair_sums(k0, n, lanes, ref_slot, w_slot, pair_index, w_chunk, diverged_step,
                    pair_sums):
    """``RMS_dw`` sums of a chunk's n steps from step k0 for ``lanes``, the other lanes of
    pairs that kept their wrench in ``w_chunk[w_slot]`` (lane blocks): ``|w_ref - w|^2``
    step by step, as ``pair_and_record`` adds them, up to the lane's diverging step."""
    for q in range(lanes.shape[0]):
        lane = lanes[q]
        last = diverged_step[lane]
        for j in range(n):
            if last >= 0 and k0 + j > last:
                break
            pair_sums[pair_index[lane]] += wrench_difference_sq(w_chunk[ref_slot[lane], j],
                                                                w_chunk[w_slot[lane], j])


@njit(cache=True, nogil=True, error_model="numpy", inline="always", _nrt=False)
def is_diverged(s, y):
    """Divergence: a non-finite ``divergence_sum`` ``s``, or ``|p| > 100 m``."""
    p2 = y[S_P] ** 2 + y[S_P + 1] ** 2 + y[S_P + 2] ** 2
    return not math.isfinite(s) or p2 > DIVERGENCE_RADIUS ** 2


@njit(cache=True, nogil=True, error_model="numpy", inline="always", _nrt=False)
def finish_step(k, k_ss, j, n_states, n_own, c, x_next, y, work, sums, ref_slot, pair,
                w_ref, pair_sums, slot, record_every, records):
    """Metric sums (``accumulate_lane``), ``RMS_dw`` sums and recording
    (``pair_and_record``); True when the lane diverged at step k (``is_diverged``,
    checked every step: cheap)."""
    accumulate_lane(k, k_ss, c, y, work, sums)
    pair_and_record(k, j, n_own, y, ref_slot, pair, w_ref, pair_sums, slot, record_every,
                    records)
    return is_diverged(divergence_sum(x_next, n_states, y), y)


@njit(cache=True, nogil=True, error_model="numpy")
def reference_chunk(k0, n, c, out):
    """The reference (S7) of steps ``k0 .. k0 + n - 1`` into ``out[:n]`` (n, 24): the
    kernel every lane would call, at the same ``t_k = k Ts``, so the same numbers."""
    rp = c.reference
    for j in range(n):
        k = k0 + j
        lissajous(k * c.sample_time, rp[0], rp[1], rp[2], rp[3], rp[4], rp[5], out[j])


# ---------------------------------------------------------------- one kernel per law
_ENGINE_TEMPLATE = '''\
"""Fast-engine kernels of controller {key!r}, generated by indindo.diagrams.fast.

Do not edit: rewritten whenever the sources it compiles change (digest {digest}).
"""
import numpy as np
from numba import njit, prange

from indindo.blocks.reference import lissajous
from indindo.diagrams.fast import allocate_and_fly, finish_step, sense_and_track
from indindo.diagrams.registry import S_OWN, S_REF, S_W
from {module} import {name} as law_step


@njit(cache=True, nogil=True, parallel=True, error_model="numpy", _nrt=False)
def advance(members, c0, c1, n_own, k0, n, x, x_next, y, exo, exo_index, ref, lanes, c, p,
            active, diverged_step, sums, k_ss, ref_slot, pair_index, w_ref, pair_sums,
            record_slot, record_every, records, works, box_works, box_status):
    """Step the group's active lanes through n steps from step k0 (lanes in parallel);
    ``ref`` (n, 24) is the reference of the chunk's steps."""
    for g in prange(members.shape[0]):
        lane = members[g]
        if not active[lane]:
            continue
        e = exo_index[lane]
        slot = record_slot[lane]
        r_slot, pair = ref_slot[lane], pair_index[lane]
        mass, drag = lanes.mass[lane], lanes.drag[lane]
        for j in range(n):
            k = k0 + j
            xl = x[lane]
            xn = x_next[lane]
            yl = y[lane]
            ex = exo[e, j]
            sense_and_track(ref[j], xl, ex, mass, drag, lanes.bias_acc[lane],
                            lanes.bias_gyro[lane], c, xn, yl)
            law_step(xl[c0:c1], xn[c0:c1], yl, p, yl[S_W:S_W + 6], yl[S_OWN:])
            allocate_and_fly(xl, ex, mass, lanes.inertia[lane], lanes.inertia_inv[lane], drag,
                             c, works[lane], box_works[lane], box_status[lane], xn, yl)
            if finish_step(k, k_ss, j, c1, n_own, c, xn, yl, works[lane], sums[lane], r_slot,
                           pair, w_ref, pair_sums, slot, record_every, records):
                active[lane] = False
                diverged_step[lane] = k
                break
            for i in range(c1):
                xl[i] = xn[i]


@njit(cache=True, nogil=True, error_model="numpy")
def step(c0, c1, t, x, exo, mass, inertia, inertia_inv, drag, bias_acc, bias_gyro, c, p, work,
         box_work, box_status, x_next, y):
    """One control step of one lane from x to x_next (y: the signals of the step)."""
    rp = c.reference
    ref = y[S_REF:S_REF + 24]
    lissajous(t, rp[0], rp[1], rp[2], rp[3], rp[4], rp[5], ref)
    sense_and_track(ref, x, exo, mass, drag, bias_acc, bias_gyro, c, x_next, y)
    law_step(x[c0:c1], x_next[c0:c1], y, p, y[S_W:S_W + 6], y[S_OWN:])
    allocate_and_fly(x, exo, mass, inertia, inertia_inv, drag, c, work, box_work, box_status,
                     x_next, y)


@njit(cache=True, nogil=True, error_model="numpy")
def run_from(c0, c1, x0, d_ext, mass, inertia, inertia_inv, drag, c, p, record_every, states,
             y):
    """Deterministic run (no wind, no noise, ideal sensors) from x0 under d_ext (n, 6)."""
    x = x0.copy()
    xn = np.zeros_like(x)
    work = np.zeros((5, 18))
    box_work = np.zeros((10, 6))
    box_status = np.zeros(12, dtype=np.int64)
    exo = np.zeros(15)
    for k in range(d_ext.shape[0]):
        for i in range(6):
            exo[3 + i] = d_ext[k, i]
        if k % record_every == 0:
            states[k // record_every, :] = x[:]
        step(c0, c1, k * c.sample_time, x, exo, mass, inertia, inertia_inv, drag, 0.0, 0.0, c,
             p, work, box_work, box_status, xn, y)
        for i in range(x.shape[0]):
            x[i] = xn[i]
'''

_ENGINES: dict[tuple, object] = {}


def engine(entry: Controller):
    """The generated kernel module of a controller (``advance``, ``step``, ``run_from``)."""
    py_func = entry.law_step.py_func
    ident = (entry.key, py_func.__module__, py_func.__qualname__, id(entry.law_step))
    mod = _ENGINES.get(ident)
    if mod is not None:
        return mod
    src = _ENGINE_TEMPLATE.format(key=entry.key, module=py_func.__module__,
                                  name=py_func.__qualname__,
                                  digest=source_digest(entry.law_step))
    path = write_generated(src, f"law_{entry.key}")
    mod = _ENGINES[ident] = exec_generated(f"indindo_engine_law_{entry.key}", path)
    return mod


# ---------------------------------------------------------------- lane layout
@dataclass(frozen=True)
class LaneLayout:
    """Where a controller's loop keeps its states (``loop.syslist`` and ``nstates``).

    ``blocks`` maps every block with states to its slice of the lane state; the plant
    comes first, the controller's blocks fill ``law`` = ``[c0, c1)``.
    """

    controller: str
    n_states: int
    law: slice
    blocks: dict

    @property
    def c0(self) -> int:
        return self.law.start

    @property
    def c1(self) -> int:
        return self.law.stop


@functools.lru_cache(maxsize=None)
def _layout(entry: Controller, settings: Settings) -> LaneLayout:
    loop = make_loop(entry.key, settings, Case("layout"))
    blocks, offset = {}, 0
    for block in loop.syslist:
        if block.nstates:
            blocks[block.name] = slice(offset, offset + block.nstates)
            offset += block.nstates
    if blocks.get("plant") != slice(0, N_PLANT):
        raise ValueError(f"loop of {entry.key!r}: the plant must hold the first {N_PLANT} "
                         f"states, got {blocks.get('plant')}")
    shared = {"plant", "reference", "imu", "tracking", "allocation"}
    other = [b.name for b in loop.syslist if b.nstates and b.name in shared - {"plant"}]
    if other:
        raise ValueError(f"loop of {entry.key!r}: shared block {other[0]!r} has states")
    # the vehicle blocks (S16) follow the plant, where shared_parameters expects them
    start = N_PLANT
    for name, where in vehicle_offsets(settings).items():
        if blocks.get(name) is None or blocks[name].start != where:
            raise ValueError(f"loop of {entry.key!r}: vehicle block {name!r} must start at "
                             f"state {where}, got {blocks.get(name)}")
        start = blocks[name].stop
    return LaneLayout(entry.key, offset, slice(start, offset), blocks)


def lane_layout(controller: str, settings: Settings) -> LaneLayout:
    """The lane-state layout of ``controller`` under ``settings`` (from its loop)."""
    return _layout(registry.get(controller), settings)


@functools.lru_cache(maxsize=None)
def _initialisers(entry: Controller, settings: Settings, case: Case) -> tuple:
    _, _, _, inits = build_chain(entry, settings, case, shared_sources(settings).__getitem__)
    layout = _layout(entry, settings)
    if set(inits) != set(layout.blocks) - {"plant"} - set(VEHICLE_BLOCKS):
        raise ValueError(f"controller {entry.key!r}: blocks with states {sorted(inits)} do "
                         f"not match its loop's {sorted(layout.blocks)}")
    vehicle = [(layout.blocks[b.name], init) for b, init in vehicle_blocks(settings)[0]
               if b.nstates]
    return tuple(vehicle) + tuple((layout.blocks[name], init) for name, init in inits.items())


def initial_loop_state(controller: str, settings: Settings, case: Case,
                       exo_0: np.ndarray) -> np.ndarray:
    """Initial lane state (n,) from the first exogenous sample (S6, S10).

    The same values, in the same order, as ``diagrams.loops.loop_initial_state`` gives the
    python-control loop (the tests check the two engines step for step).
    """
    entry = registry.get(controller)
    layout = _layout(entry, settings)
    x = np.zeros((1, layout.n_states))
    rows = first_sample_rows(settings, case, np.asarray(exo_0, dtype=float).reshape(1, N_EXO))
    _write_initial_states(layout, _initialisers(entry, settings, case), settings, rows,
                          np.zeros(1, np.int64), x, np.zeros(1, np.int64))
    return x[0]


def _write_initial_states(layout: LaneLayout, initialisers: tuple, settings: Settings,
                          rows: dict, row_of: np.ndarray, x: np.ndarray,
                          lanes: np.ndarray) -> None:
    """The initial states of the lanes ``lanes`` of one law and case into their rows of
    ``x``: lane ``lanes[i]`` starts from realisation ``row_of[i]`` of the first samples
    ``rows`` (``loops.first_sample_rows``).

    The plant's part, ``FirstSample`` and ``ConstantState`` initialisers are written for
    all the lanes at once; any other initialiser is called lane by lane with the
    realisation's first samples (``loops.first_samples``' dict).
    """
    x[lanes, 0:N_STATE] = rows["x0"]
    x[lanes, W_HELD:W_HELD + 6] = rows["w_hover"]
    x[lanes, WIND_HELD:WIND_HELD + 3] = rows["v_wind0"][row_of]
    x[lanes, DEXT_HELD:DEXT_HELD + 6] = rows["d_ext0"][row_of]
    samples: dict[int, dict] = {}  # realisation -> its first samples, when a call needs them
    for where, init in initialisers:
        size = where.stop - where.start
        if isinstance(init, (FirstSample, ConstantState)):
            if isinstance(init, ConstantState):
                value = np.asarray(init.value, dtype=float)
            else:
                value = rows[init.name]
                value = (value[init.start:init.stop] if value.ndim == 1
                         else value[row_of, init.start:init.stop])
            if value.shape[-1] != size:
                raise ValueError(f"initialiser {init!r} gives {value.shape[-1]} values for a "
                                 f"block of {size} states")
            x[lanes, where] = value
            continue
        for lane, r in zip(lanes.tolist(), row_of.tolist()):
            if r not in samples:
                samples[r] = {name: value[r] if name in REALISATION_SAMPLES else value.copy()
                              for name, value in rows.items()}
            value = init(samples[r], settings)
            if getattr(value, "shape", None) == (size,):
                x[lane, where] = value  # the common case: already the block's state vector
            else:
                x[lane, where] = np.asarray(value, dtype=float).reshape(size)


# ---------------------------------------------------------------- the Python API
@dataclass(frozen=True)
class Lane:
    """One lane: a controller on one realisation of a case.

    ``case_index`` and ``rep`` (with ``seed``) select the random streams (S11); lanes
    with the same (case_index, rep, seed) share wind and noise (common random numbers).
    """

    controller: str
    case: Case
    case_index: int = 0
    rep: int = 0
    seed: int = 0
    record: bool = False


@dataclass
class BatchResult:
    """What ``run_lanes`` returns: per-lane metrics, status and optional trajectories.

    ``pair_rms_dw[(a, b)]`` is ``RMS_dw`` between lane ``a`` (the reference controller)
    and lane ``b`` (another controller) of the same realisation. ``wall_time`` [s] is the
    whole call, ``setup_time`` [s] its part before the first step (the lanes' parameters,
    streams, first chunk and initial states); ``chunk`` the steps per chunk it used.
    """

    lanes: list[Lane]
    metrics: list[dict[str, float]]
    diverged_at: list[float | None]
    pair_rms_dw: dict[tuple[int, int], float]
    runs: dict[int, Run] = field(default_factory=dict)
    wall_time: float = 0.0
    n_steps: int = 0
    reference: str = "indi"
    setup_time: float = 0.0
    chunk: int = 0

    def rms_dw(self, other: str) -> dict[tuple[str, int, int, int], float]:
        """``RMS_dw`` of ``other`` against the reference, by (case, case_index, rep, seed)."""
        out = {}
        for (a, b), value in self.pair_rms_dw.items():
            lb = self.lanes[b]
            if lb.controller == other:
                out[(lb.case.name, lb.case_index, lb.rep, lb.seed)] = value
        return out


def _realisations(lanes: Sequence[Lane], sample_time: float) -> tuple[
        ExogenousBatch, np.ndarray, np.ndarray]:
    """The streams of the lanes' distinct realisations, in the order they first appear, the
    realisation of each lane (n_lanes,), and a code of each lane's (seed, case index, rep)
    (n_lanes,: equal codes, equal keys).

    Lanes share a realisation when their (seed, case index, rep) and their case's wind and
    sensor are equal (S11: the same numbers). Keys are checked once per lane.
    """
    if not lanes:
        return ExogenousBatch([]), np.zeros(0, np.int64), np.zeros(0, np.int64)
    key_code, keys = _lane_keys(lanes)
    cases: dict[int, int] = {}  # id(case) -> its (wind, sensor) model; the cases live
    models: dict[tuple, int] = {}  # through this call, so their identities are stable
    for ln in lanes:
        if id(ln.case) not in cases:
            cases[id(ln.case)] = models.setdefault((ln.case.wind, ln.case.sensor), len(models))
    lane_model = np.array([cases[id(ln.case)] for ln in lanes], np.int64)
    first, exo_index = _first_appearance(np.column_stack([lane_model, key_code]))
    own = key_code[first]  # the key of each realisation
    batch = ExogenousBatch.of_realisations(
        list(models), sample_time, lane_model[first],
        keys[own] if isinstance(keys, np.ndarray) else [keys[k] for k in own])
    return batch, exo_index, key_code


def _lane_keys(lanes: Sequence[Lane]) -> tuple[np.ndarray, np.ndarray | list]:
    """The lanes' distinct (seed, case index, rep) in the order they first appear: the
    number of each lane's key (n_lanes,), and the keys (a (m, 3) int64 array, or a list of
    int tuples when a key does not fit 64 bits)."""
    # per lane only ints (which the garbage collector does not track): at 10^4 lanes a
    # tuple per lane would start full collections of the caller's heap
    seeds, indices, reps = ([ln.seed for ln in lanes], [ln.case_index for ln in lanes],
                            [ln.rep for ln in lanes])
    if not all(type(v) is int for v in itertools.chain(seeds, indices, reps)):
        checked = [realisation_key(*key) for key in zip(seeds, indices, reps)]  # names a bad one
        seeds, indices, reps = ([k[j] for k in checked] for j in range(3))
    try:
        keys = np.array([seeds, indices, reps], np.int64).T.reshape(-1, 3)
    except OverflowError:  # a key beyond 64 bits: numbered one by one
        codes: dict[tuple, int] = {}
        key_code = np.array([codes.setdefault(k, len(codes))
                             for k in zip(seeds, indices, reps)], np.int64)
        return key_code, list(codes)
    if keys.min() < 0:
        for key in zip(seeds, indices, reps):
            realisation_key(*key)  # the one-line error of the negative key
    first_key, key_code = _first_appearance(keys)
    return key_code, keys[first_key]


def _first_appearance(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct rows of ``rows`` (n, k) in the order they first appear: the index of
    each one's first row, and the number of the distinct row of each row (n,)."""
    _, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    return first[order], rank[inverse.reshape(-1)]


def chunk_steps(n_sources: int, n_wrench_lanes: int, n_steps: int,
                chunk: int | None = None) -> int:
    """Steps per chunk of ``run_lanes``: ``chunk`` when given, else ``DEFAULT_CHUNK``
    shortened so that the per-chunk buffers stay within ``CHUNK_BYTES`` (never above the
    horizon, at least 1).

    The buffers per step of a chunk: two chunks of wind and noise per realisation
    (``N_EXO`` floats each), the wrench of every lane of an ``RMS_dw`` pair (6 each,
    ``n_wrench_lanes``), the reference (24), and the draws of the realisation being drawn
    (``DRAW_FLOATS``).
    """
    if chunk is None:
        per_step = 8 * (2 * N_EXO * n_sources + 6 * n_wrench_lanes + 24 + DRAW_FLOATS)
        chunk = max(1, min(DEFAULT_CHUNK, CHUNK_BYTES // per_step))
    return max(1, min(int(chunk), int(n_steps)))


def _draw_chunk(streams: ExogenousBatch, exo: np.ndarray, k0: int, n: int,
                d_ext: np.ndarray | None, sources: slice = slice(None)) -> None:
    """The next ``n`` samples of the wind and noise of the realisations ``sources`` into
    their rows of ``exo[:, :n]`` (each source draws its chunks in order, so the numbers do
    not depend on the chunk, nor on the slices)."""
    streams.take_into(exo, n, sources)
    if d_ext is not None:
        exo[sources, :n, 3:9] = d_ext[k0:k0 + n]


def _source_slices(n_sources: int, n_threads: int) -> list[slice]:
    """The realisations in slices of about two per thread, drawn side by side."""
    size = max(1, -(-n_sources // (2 * n_threads)))
    return [slice(a, min(a + size, n_sources)) for a in range(0, n_sources, size)]


def _pairs(lanes: Sequence[Lane], reference: str, key_code: np.ndarray) -> np.ndarray:
    """(reference lane, other lane) of every realisation that has the reference.

    The lanes of a realisation have the same case name and key (``key_code``, from
    ``_realisations``); of several lanes of one controller on it, the last counts. The
    realisations come in the order they first appear, on each the controllers in the order
    they first appear on it.
    """
    names: dict[str, int] = {}
    controllers: dict[str, int] = {}
    name_code = np.array([names.setdefault(ln.case.name, len(names)) for ln in lanes], np.int64)
    law = np.array([controllers.setdefault(ln.controller, len(controllers)) for ln in lanes],
                   np.int64)
    if reference not in controllers:
        return np.zeros((0, 2), np.int64)
    _, real = _first_appearance(np.column_stack([name_code, key_code]))
    # a cell: one controller on one realisation, its last lane
    _, cell = _first_appearance(np.column_stack([real, law]))
    last = np.full(cell.max() + 1, -1, np.int64)
    np.maximum.at(last, cell, np.arange(len(lanes)))
    cell_real, cell_law = real[last], law[last]
    order = np.lexsort((np.arange(last.size), cell_real))  # by realisation, then appearance
    last, cell_real, cell_law = last[order], cell_real[order], cell_law[order]
    is_ref = cell_law == controllers[reference]
    ref_lane = np.full(real.max() + 1, -1, np.int64)
    ref_lane[cell_real[is_ref]] = last[is_ref]
    keep = ~is_ref & (ref_lane[cell_real] >= 0)
    return np.column_stack([ref_lane[cell_real[keep]], last[keep]]).astype(np.int64)


def run_lanes(lanes: Sequence[Lane], settings: Settings, *, n_steps: int | None = None,
              record_every: int = 1, chunk: int | None = None,
              d_ext: np.ndarray | None = None,
              progress: Callable[[int, int], None] | None = None,
              reference: str = "indi", lane_blocks: bool | None = None) -> BatchResult:
    """Simulate many lanes with the fast engine.

    Parameters
    ----------
    lanes : the lanes, of any registered controllers.
    settings : shared model settings.
    n_steps : horizon in steps (default ``settings.n_steps``).
    record_every : keep every m-th step of the recorded lanes' signals.
    chunk : steps per chunk of streamed wind / noise (default ``DEFAULT_CHUNK``, shortened
        so the chunk buffers stay within ``CHUNK_BYTES``: ``chunk_steps``); the results do
        not depend on it.
    d_ext : optional (n_steps, 6) external wrench applied to every lane.
    progress : called as ``progress(steps_done, n_steps)`` after each chunk.
    reference : the controller every other one of a realisation is compared with
        (``RMS_dw``).
    lane_blocks : step a law's lanes in blocks of ``LANE_BLOCK`` (``diagrams.block_engine``,
        the paper's vehicle only) or lane by lane (False); the default (None) uses blocks
        for every law with at least ``MIN_BLOCK_LANES`` lanes. The results do not depend
        on it, bit for bit.
    """
    lanes = list(lanes)
    n_lanes = len(lanes)
    entries = [registry.get(ln.controller) for ln in lanes]
    registry.get(reference)
    n_total = settings.n_steps if n_steps is None else int(n_steps)
    if n_total < 1:
        raise ValueError(f"n_steps must be >= 1, got {n_steps!r}")
    if int(record_every) != record_every or record_every < 1:
        raise ValueError(f"record_every must be an integer >= 1, got {record_every!r}")
    if d_ext is not None:
        d_ext = np.asarray(d_ext, dtype=float)
        if d_ext.shape != (n_total, 6):
            raise ValueError(f"d_ext must have shape ({n_total}, 6), got {d_ext.shape}")
    if chunk is not None and (int(chunk) != chunk or chunk < 1):
        raise ValueError(f"chunk must be an integer >= 1, got {chunk!r}")
    if lane_blocks not in (None, True, False):
        raise ValueError(f"lane_blocks must be None, True or False, got {lane_blocks!r}")
    if lane_blocks and not settings.vehicle.is_paper_model:
        raise ValueError("lane_blocks=True needs the paper's vehicle, got settings.vehicle="
                         f"{settings.vehicle!r}")
    t0 = time.perf_counter()
    Ts = settings.sample_time
    c = shared_parameters(settings)
    params = lane_parameters([ln.controller for ln in lanes], [ln.case for ln in lanes], settings)

    # one group per controller: its lanes, layout, packed parameters and kernels; the
    # reference's group steps its lanes one by one first (the others read its wrench)
    groups = {}
    for i in sorted(range(n_lanes), key=lambda i: entries[i].key != reference):
        entry = entries[i]
        if entry.key not in groups:
            groups[entry.key] = (entry, [], _layout(entry, settings), entry.pack(settings),
                                 engine(entry))
        groups[entry.key][1].append(i)

    # one exogenous stream per distinct realisation (common random numbers)
    streams, exo_index, key_code = _realisations(lanes, Ts)
    n_sources = len(streams)
    pairs = _pairs(lanes, reference, key_code)

    # the reference lane of each pair keeps its wrench of the chunk, the other lane sums
    # its distance to it (a lane in a block keeps its wrench too, in its own slot
    # ``w_slot``: the sums of block lanes follow the chunk, ``chunk_pair_sums``)
    ref_lanes = np.unique(pairs[:, 0])
    ref_slot = np.full(n_lanes, -1, np.int64)
    ref_slot[ref_lanes] = np.arange(ref_lanes.size)
    pair_index = np.full(n_lanes, -1, np.int64)
    pair_index[pairs[:, 1]] = np.arange(len(pairs))
    w_slot = ref_slot.copy()
    w_slot[pairs[:, 1]] = ref_lanes.size + np.arange(len(pairs))
    ref_slot[pairs[:, 1]] = ref_slot[pairs[:, 0]]

    n_x = max(g[2].n_states for g in groups.values()) if groups else N_PLANT
    n_y = S_OWN + max((g[0].n_out + g[0].n_scratch for g in groups.values()), default=0)
    x = np.zeros((n_lanes, n_x))
    x_next = np.zeros_like(x)
    y = np.zeros((n_lanes, n_y))
    works = np.zeros((n_lanes, 5, 18))
    box_works = np.zeros((n_lanes, BOX_WORK, 6))
    box_status = np.zeros((n_lanes, BOX_STATUS), dtype=np.int64)
    active = np.ones(n_lanes, dtype=np.bool_)
    diverged_step = np.full(n_lanes, -1, np.int64)
    sums = np.zeros((n_lanes, N_SUMS + N_VEHICLE_SUMS))
    pair_sums = np.zeros(len(pairs))
    record_slot = np.full(n_lanes, -1, np.int64)
    recorded = [i for i, ln in enumerate(lanes) if ln.record]
    record_slot[recorded] = np.arange(len(recorded))
    n_records = (n_total + record_every - 1) // record_every
    n_rec = N_COMMON + max((entries[i].n_out for i in recorded), default=0)
    records = np.zeros((len(recorded), n_records, n_rec))
    k_ss = int(round(settings.steady_state_start / Ts))
    members = {key: np.array(g[1], dtype=np.int64) for key, g in groups.items()}

    # buffers reused by every chunk (the kernels read the first n steps of them): the
    # wind and noise of two chunks (the next one is drawn while the lanes step this one),
    # the wrench of every lane of a pair, the reference trajectory
    chunk = chunk_steps(n_sources, ref_lanes.size + len(pairs), n_total, chunk)
    exo = [np.zeros((n_sources, chunk, N_EXO)) for _ in range(2)]
    w_chunk = np.zeros((ref_lanes.size + len(pairs), chunk, 6))  # reference lanes first
    ref = np.zeros((chunk, 24))
    starts = list(range(0, n_total, chunk))
    # one pool of the engine's threads draws and steps: the realisations are drawn in
    # slices (``_source_slices``) beside the work of the main thread or of the pool
    n_threads = numba.get_num_threads()
    workers = ThreadPoolExecutor(max_workers=n_threads)
    slices = _source_slices(n_sources, n_threads)

    def draw(k0, n, into):
        """Start drawing the chunk of n steps at k0 into ``into``; its futures."""
        return [workers.submit(_draw_chunk, streams, into, k0, n, d_ext, sl) for sl in slices]

    def step_blocks(key, b0, b1, k0, n, exo_chunk):
        """Blocks ``b0 .. b1 - 1`` of law ``key`` through the n steps of the chunk at k0."""
        entry, p = groups[key][0], groups[key][3]
        kernel, blocks, uniform, block_lanes = blocked[key][:4]
        kernel.advance(blocks, b0, b1, uniform, block_lanes, entry.n_out, k0, n, exo_chunk,
                       exo_index, ref, c, p, active, diverged_step, k_ss, w_slot, w_chunk,
                       record_slot, record_every, records)

    try:
        # the first samples initialise the lanes; the rest of the first chunk is drawn
        # meanwhile (each stream continues in order: the same numbers)
        _draw_chunk(streams, exo[0], 0, 1, d_ext)
        first = min(chunk, n_total)
        rest_of_first = draw(1, first - 1, exo[0][:, 1:]) if first > 1 else []
        blocked, tasks, one_by_one, block_pairs = _set_up_lanes(
            lanes, settings, groups, members, exo[0], exo_index, x, c, params, lane_blocks,
            pair_index)
        for future in rest_of_first:
            future.result()
        setup_time = time.perf_counter() - t0
        in_pool = len(tasks) > 1 and n_threads > 1

        for i, done in enumerate(starts):
            n = min(chunk, n_total - done)
            buf = exo[i % 2]
            reference_chunk(done, n, c, ref)
            # every law's blocks at once (they read no other lane), the next chunk drawn
            # beside them; then the lanes one by one (the reference's first), then the
            # RMS_dw sums of the block lanes
            stepping = ([workers.submit(step_blocks, *task, done, n, buf) for task in tasks]
                        if in_pool else [])
            pending = []
            if i + 1 < len(starts):
                k1 = starts[i + 1]
                pending = draw(k1, min(chunk, n_total - k1), exo[(i + 1) % 2])
            if not in_pool:
                for task in tasks:
                    step_blocks(*task, done, n, buf)
            for future in stepping:
                future.result()
            for key, (entry, _, layout, p, kernels) in groups.items():
                if not one_by_one[key].size:
                    continue
                # no more threads than lanes: an idle thread would spin at the barrier
                numba.set_num_threads(max(1, min(n_threads, one_by_one[key].size)))
                kernels.advance(one_by_one[key], layout.c0, layout.c1, entry.n_out, done, n,
                                x, x_next, y, buf, exo_index, ref, params, c, p, active,
                                diverged_step, sums, k_ss, ref_slot, pair_index, w_chunk,
                                pair_sums, record_slot, record_every, records, works,
                                box_works, box_status)
            if block_pairs.size:
                chunk_pair_sums(done, n, block_pairs, ref_slot, w_slot, pair_index, w_chunk,
                                diverged_step, pair_sums)
            for future in pending:
                future.result()
            if progress is not None:
                progress(done + n, n_total)
    finally:
        numba.set_num_threads(n_threads)
        workers.shutdown(wait=True, cancel_futures=True)

    for _, blocks, _, block_lanes, layout, _ in blocked.values():
        in_block = block_lanes >= 0  # the lanes' metric sums, kept in their blocks
        block_sums = layout.lane(blocks, "sums", sums.shape[1]).transpose(0, 2, 1)
        sums[block_lanes[in_block]] = block_sums[in_block]
    diverged_at = [None if d < 0 else float(d * Ts) for d in diverged_step]
    metrics = metrics_of_runs(sums, n_total, k_ss, Ts)
    for i, (m, v) in enumerate(zip(metrics, vehicle_metrics_of_runs(sums[:, N_SUMS:], n_total,
                                                                    k_ss, c.limits))):
        m.update(v)
        if diverged_at[i] is not None:
            metrics[i] = {k: math.nan for k in m}
    pair_rms = {}
    for p, (a, b) in enumerate(pairs):
        bad = diverged_at[a] is not None or diverged_at[b] is not None
        pair_rms[(int(a), int(b))] = math.nan if bad else math.sqrt(pair_sums[p] / n_total)
    runs = {}
    t = np.arange(0, n_total, record_every) * Ts
    for i in recorded:
        ln = lanes[i]
        rec = records[record_slot[i]]
        signals, offset = {}, 0
        for name, size in loop_outputs(ln.controller):
            signals[name] = rec[:, offset:offset + size].copy()
            offset += size
        run = Run(ln.controller, ln.case.name, ln.rep, t, signals)
        if diverged_at[i] is not None:
            run.status, run.diverged_at = f"diverged at t={diverged_at[i]:.4g} s", diverged_at[i]
            keep = t <= diverged_at[i]
            run.t = t[keep]
            run.signals = {k: v[keep] for k, v in run.signals.items()}
        runs[i] = run
    return BatchResult(lanes, metrics, diverged_at, pair_rms, runs,
                       time.perf_counter() - t0, n_total, reference, setup_time, chunk)


def prepare_lane_blocks(controllers: Sequence[str], settings: Settings) -> dict[str, bool]:
    """Compile the block kernels (``diagrams.block_engine``) of ``controllers`` under
    ``settings`` into numba's cache, if they are not there yet; whether each law has them.

    ``run_lanes`` does this by itself when it first needs them; calling it first moves the
    compilation (once per machine) out of the first run.
    """
    entries = [registry.get(name) for name in controllers]
    if not settings.vehicle.is_paper_model:
        return {entry.key: False for entry in entries}
    n_u = allocation_matrix(settings.platform).shape[1]
    layouts = [block_engine.block_layout(entry, _layout(entry, settings), n_u)
               for entry in entries]
    kernels = block_engine.block_engines(entries, layouts)
    return {entry.key: kernel is not None for entry, kernel in zip(entries, kernels)}


def _set_up_lanes(lanes, settings, groups, members, exo_0, exo_index, x, c, params,
                  lane_blocks, pair_index):
    """The lanes' initial states into ``x`` (from the first samples ``exo_0[:, 0]`` of their
    realisations), then the groups' blocks: (``_block_groups``, ``_block_tasks``, the lanes
    of each group that step one by one, the block lanes of ``RMS_dw`` pairs)."""
    _initial_states(lanes, settings, groups, members, exo_0[:, 0], exo_index, x)
    blocked = _block_groups(groups, members, lane_blocks, c, x, params)
    n_threads = numba.get_num_threads()
    tasks = _block_tasks(blocked, n_threads)
    # lanes stepped one by one: groups without blocks, and what did not fill a block
    one_by_one = {key: blocked[key][5] if key in blocked else members[key] for key in groups}
    block_pairs = np.array([lane for key in blocked for lane in blocked[key][3].ravel()
                            if lane >= 0 and pair_index[lane] >= 0], np.int64)
    return blocked, tasks, one_by_one, block_pairs


def _initial_states(lanes, settings, groups, members, exo_0, exo_index, x) -> None:
    """Every lane's initial state into its row of ``x``, case by case and law by law: the
    first samples of a case's realisations at once (``loops.first_sample_rows``, from their
    first exogenous samples ``exo_0``), then ``_write_initial_states``."""
    # cases by object identity (the objects live through this call): hashing a case, a
    # nested frozen dataclass, once per lane would cost more than the rest
    cases: dict[int, int] = {}
    case_list: list[Case] = []
    for ln in lanes:
        if id(ln.case) not in cases:
            cases[id(ln.case)] = len(case_list)
            case_list.append(ln.case)
    case_of = np.array([cases[id(ln.case)] for ln in lanes], np.int64)
    law_of = np.empty(len(lanes), np.int64)
    for g, key in enumerate(groups):
        law_of[members[key]] = g
    for ci, case in enumerate(case_list):
        in_case = np.flatnonzero(case_of == ci)
        realisations, row_of = np.unique(exo_index[in_case], return_inverse=True)
        rows = first_sample_rows(settings, case, exo_0[realisations])
        for g, (entry, _, layout, *_) in enumerate(groups.values()):
            mine = law_of[in_case] == g
            if mine.any():
                _write_initial_states(layout, _initialisers(entry, settings, case), settings,
                                      rows, row_of.reshape(-1)[mine], x, in_case[mine])


def _block_groups(groups: dict, members: dict, lane_blocks: bool | None, c: Shared,
                  x: np.ndarray, params: Lanes) -> dict:
    """The groups that step in blocks: key -> (block kernels, block arrays (n_blocks,
    size), uniform array, lane of each block slot (n_blocks, LANE_BLOCK; -1 a filler),
    block layout, the group's lanes that step one by one).

    A block's filler slots copy its first lane, so that they compute ordinary numbers. By
    default (``lane_blocks`` None) the lanes beyond the last full block step one by one
    when they are fewer than ``MIN_BLOCK_LANES`` (a block of them would cost more);
    ``lane_blocks=True`` puts every lane in a block.
    """
    if c.vehicle or lane_blocks is False:
        return {}
    keys = [key for key in groups
            if lane_blocks or members[key].size >= block_engine.MIN_BLOCK_LANES]
    layouts = [block_engine.block_layout(groups[k][0], groups[k][2], c.F.shape[1])
               for k in keys]
    kernels = block_engine.block_engines([groups[k][0] for k in keys], layouts)
    out = {}
    B = LANE_BLOCK
    for key, layout, kernel in zip(keys, layouts, kernels):
        if kernel is None:
            continue
        lanes, rest = members[key], members[key][:0]
        extra = lanes.size % B
        if not lane_blocks and lanes.size > B and extra < block_engine.MIN_BLOCK_LANES:
            lanes, rest = lanes[:lanes.size - extra], lanes[lanes.size - extra:]
        n_blocks = -(-lanes.size // B)
        block_lanes = np.full(n_blocks * B, -1, np.int64)
        block_lanes[:lanes.size] = lanes
        block_lanes = block_lanes.reshape(n_blocks, B)
        source = np.where(block_lanes >= 0, block_lanes, block_lanes[:, :1])  # fillers
        blocks = np.zeros((n_blocks, layout.size))

        def put(region, values):  # values (n_blocks, B, n)
            n = values.shape[2]
            layout.lane(blocks, region, n)[:] = values.transpose(0, 2, 1)

        put("x", x[source, :layout.n_x])
        put("mass", params.mass[source][..., None])
        put("drag", params.drag[source][..., None])
        put("bias_acc", params.bias_acc[source][..., None])
        put("bias_gyro", params.bias_gyro[source][..., None])
        put("inertia", params.inertia[source].reshape(n_blocks, B, 9))
        put("inertia_inv", params.inertia_inv[source].reshape(n_blocks, B, 9))
        uniform = np.zeros(layout.uniform_size)
        for region, value in (("gains", c.gains), ("r_cp", c.r_cp), ("F", c.F),
                              ("F_inv", c.F_inv)):
            layout.uniform(uniform, region)[:] = np.asarray(value).ravel()
        out[key] = (kernel, blocks, uniform, block_lanes, layout, rest)
    return out


def _block_tasks(blocked: dict, n_threads: int) -> list[tuple[str, int, int]]:
    """(group, first block, end block) ranges of every blocked group: about two per
    thread and group, so that ``n_threads`` threads share them evenly."""
    tasks = []
    for key, (_, blocks, *_) in blocked.items():
        n_blocks = blocks.shape[0]
        size = max(1, -(-n_blocks // (2 * n_threads)))
        tasks.extend((key, b, min(b + size, n_blocks)) for b in range(0, n_blocks, size))
    return tasks


def simulate_fast(controller: str, case: Case, settings: Settings, *, seed: int = 0,
                  case_index: int = 0, rep: int = 0, n_steps: int | None = None,
                  record_every: int = 1, d_ext: np.ndarray | None = None) -> Run:
    """One realisation with the fast engine; the same ``Run`` as ``simulate_control``."""
    result = run_lanes([Lane(controller, case, case_index, rep, seed, record=True)], settings,
                       n_steps=n_steps, record_every=record_every, d_ext=d_ext)
    return result.runs[0]


def _one_lane(controller: str, settings: Settings, case: Case, x: np.ndarray):
    entry = registry.get(controller)
    layout = _layout(entry, settings)
    x = np.asarray(x, dtype=float)
    if x.shape != (layout.n_states,):
        raise ValueError(f"x must have shape ({layout.n_states},) for {controller!r}, "
                         f"got {x.shape}")
    return entry, layout, lane_parameters([controller], [case], settings)


def fast_step(controller: str, settings: Settings, case: Case, x: np.ndarray,
              exo: np.ndarray, t: float = 0.0) -> np.ndarray:
    """One step of the compiled loop from a python-control-ordered loop state.

    Parameters
    ----------
    x : (n,) state of ``make_loop(controller, settings, case)``.
    exo : (15,) ``[v_wind, d_ext, n_acc, n_gyro]``.
    t : time of the step (enters the reference only).

    Returns
    -------
    (n,) the next state, in the same order.
    """
    entry, layout, p = _one_lane(controller, settings, case, x)
    exo = np.asarray(exo, dtype=float).reshape(N_EXO)
    xn = np.zeros(layout.n_states)
    y = np.zeros(S_OWN + entry.n_out + entry.n_scratch)
    engine(entry).step(layout.c0, layout.c1, float(t), np.asarray(x, dtype=float).copy(), exo,
                       p.mass[0], p.inertia[0], p.inertia_inv[0], p.drag[0], p.bias_acc[0],
                       p.bias_gyro[0], shared_parameters(settings), entry.pack(settings),
                       np.zeros((5, 18)), np.zeros((BOX_WORK, 6)),
                       np.zeros(BOX_STATUS, dtype=np.int64), xn, y)
    return xn


def simulate_from(controller: str, settings: Settings, case: Case, x0: np.ndarray,
                  d_ext: np.ndarray, *, record_every: int = 1) -> np.ndarray:
    """Deterministic run of the compiled loop from a loop state (no wind, no noise).

    The IMU is ideal (no bias); ``d_ext`` (n, 6) is the external wrench of each step.
    Returns the loop states ``x_k`` (k = 0, record_every, ...) as (n_rec, n).
    """
    entry, layout, p = _one_lane(controller, settings, case, x0)
    d_ext = np.ascontiguousarray(d_ext, dtype=float)
    if d_ext.ndim != 2 or d_ext.shape[1] != 6:
        raise ValueError(f"d_ext must have shape (n, 6), got {d_ext.shape}")
    if int(record_every) != record_every or record_every < 1:
        raise ValueError(f"record_every must be an integer >= 1, got {record_every!r}")
    states = np.zeros(((d_ext.shape[0] + record_every - 1) // record_every, layout.n_states))
    y = np.zeros(S_OWN + entry.n_out + entry.n_scratch)
    engine(entry).run_from(layout.c0, layout.c1, np.asarray(x0, dtype=float), d_ext,
                           p.mass[0], p.inertia[0], p.inertia_inv[0], p.drag[0],
                           shared_parameters(settings), entry.pack(settings), int(record_every),
                           states, y)
    return states
