"""The fast engine's step kernels: the shared part of a control step (MODEL.md S10, S16).

One control step of a lane is ``sense_and_track`` (IMU, outer loop), the law's step
(``registry.Controller.law_step``), ``allocate_and_fly`` (allocation, the vehicle's
actuation, plant) and ``finish_step`` (metric sums, ``RMS_dw`` sums, records, divergence).
They call the very block kernels the python-control blocks call; every offset they read
is a name of ``diagrams.fast.layout`` (or ``registry.S_*``). The ``paper_*`` functions are
the paper's vehicle's path. The lane blocks (``diagrams.block_engine``) call the same
functions on lane views, under rotor limits in three parts (``allocate``,
``allocate_in_box`` for the lanes outside the box, ``drive_and_fly``), the parts
``allocate_and_fly`` calls in that order. All are compiled with the flag sets of
``blocks._jit``.
"""
from __future__ import annotations

import math

from indindo.blocks._jit import kernel, small_kernel
from indindo.blocks.allocation import matvec
from indindo.blocks.estimation import (attitude_estimate_step, estimator_outputs,
                                       pose_sensor_step, position_estimate_step)
from indindo.blocks.plant import N_STATE, plant_step, translational_acceleration
from indindo.blocks.references import fill_reference
from indindo.blocks.rotors import (in_box, rotor_input, rotor_model_step, rotor_step,
                                   warm_box_solve)
from indindo.blocks.sensors import imu_measure, specific_force_measure, world_acceleration
from indindo.blocks.tracking import tracking_errors, tracking_law

from ..metrics import (N_SUMS, accumulate_step, accumulate_vehicle_step, demanded_input,
                       wrench_difference_sq)
from ..registry import (N_COMMON, S_ACC, S_ACC_MEAS, S_EP, S_ER, S_NU, S_OMEGA, S_OMEGA_FB,
                        S_OMEGA_MEAS, S_OWN, S_P, S_P_FB, S_R, S_R_FB, S_U, S_V_FB, S_W,
                        S_W_APPLIED)
from ..simulate import DIVERGENCE_RADIUS
from .layout import (BOX_PATTERN_ROW, DEXT_HELD, DEXT_HELD_END, EST_R_HAT, EXO_D_EXT, EXO_D_EXT_END,
                     EXO_N_ACC, EXO_N_ACC_END, EXO_N_GYRO, EXO_N_GYRO_END, EXO_N_POSE,
                     EXO_N_POSE_END, EXO_V_WIND, EXO_V_WIND_END, N_ESTIMATOR, POSE_FRESH,
                     S_FED_BACK, S_FED_BACK_END, S_POSE, S_POSE_END, FEEDBACK_COMMANDED,
                     FEEDBACK_MEASURED, FEEDBACK_MODELLED, N_IMU_ACC, N_IMU_GYRO, S_COMMAND,
                     S_COMMAND_END, S_IMU_ACC, S_IMU_END, S_IMU_GYRO, S_IMU_RAW_ACC, S_IMU_RAW_END,
                     S_IMU_RAW_GYRO, S_MODEL_INPUT, S_MODEL_INPUT_END, S_ROTOR_INPUT,
                     S_ROTOR_INPUT_END, S_WRENCH_DELAYED, S_WRENCH_DELAYED_END, W_HELD, W_HELD_END,
                     W_HELD_FORCE_END, WIND_HELD, WIND_HELD_END, X_OMEGA, X_OMEGA_END, X_R, X_R_END)

__all__ = ["delay_shift", "vehicle_sense", "estimate_attitude", "estimate_position", "track",
           "paper_sense_and_track", "sense_and_track", "allocate", "allocate_in_box",
           "vehicle_drive", "vehicle_actuate", "fly", "paper_allocate_and_fly", "drive_and_fly",
           "allocate_and_fly", "accumulate_metrics", "accumulate_lane", "divergence_sum",
           "keep_wrench", "record_step", "pair_and_record", "chunk_pair_sums", "is_diverged",
           "finish_step", "reference_chunk"]


@small_kernel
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


@small_kernel
def vehicle_sense(k, x, exo, acc, bias_acc, bias_gyro, c, x_next, y):
    """The IMU under the vehicle options (S16): raw measurement (paper or specific force),
    its delay line, then ``a = R f - g e3`` with the attitude of step k (under state
    estimation the estimated one, ``estimate``); the laws' applied wrench from the
    rotor-speed feedback, under matched IMU latency through its delay line
    (``c.o_wrench_delay``, ``c.d_imu`` samples, stepped for every law), whose output the
    laws that read the IMU read (``c.delayed_wrench``)."""
    body = x[0:N_STATE]
    raw_acc, raw_gyro = y[S_IMU_RAW_ACC:S_IMU_RAW_GYRO], y[S_IMU_RAW_GYRO:S_IMU_RAW_END]
    n_acc, n_gyro = exo[EXO_N_ACC:EXO_N_ACC_END], exo[EXO_N_GYRO:EXO_N_GYRO_END]
    if c.specific_force:
        specific_force_measure(acc, body[X_R:X_R_END], body[X_OMEGA:X_OMEGA_END], n_acc, n_gyro,
                               bias_acc, bias_gyro, c.gravity, raw_acc, raw_gyro)
    else:
        imu_measure(acc, body[X_OMEGA:X_OMEGA_END], n_acc, n_gyro, bias_acc, bias_gyro, raw_acc,
                    raw_gyro)
    meas_acc, meas_gyro = y[S_IMU_ACC:S_IMU_GYRO], y[S_IMU_GYRO:S_IMU_END]
    if c.d_imu > 0:
        delay_shift(x, x_next, c.o_acc_delay, N_IMU_ACC, c.d_imu, raw_acc, meas_acc)
        delay_shift(x, x_next, c.o_gyro_delay, N_IMU_GYRO, c.d_imu, raw_gyro, meas_gyro)
    else:
        for i in range(S_IMU_END - S_IMU_ACC):
            y[S_IMU_ACC + i] = y[S_IMU_RAW_ACC + i]
    if c.estimation:  # the pose sample and the attitude estimate of step k first
        estimate_attitude(k, x, exo, meas_gyro, c, x_next, y)
    if c.specific_force:
        R, at = (x_next, c.o_estimator + EST_R_HAT) if c.estimation else (body, X_R)
        a0, a1, a2 = world_acceleration(R, meas_acc[0], meas_acc[1], meas_acc[2], c.gravity, at)
        y[S_ACC_MEAS] = a0
        y[S_ACC_MEAS + 1] = a1
        y[S_ACC_MEAS + 2] = a2
    else:
        for i in range(N_IMU_ACC):
            y[S_ACC_MEAS + i] = meas_acc[i]
    for i in range(N_IMU_GYRO):
        y[S_OMEGA_MEAS + i] = meas_gyro[i]
    if c.estimation:
        estimate_position(k, y[S_ACC_MEAS:S_ACC_MEAS + 3], c, x_next, y)
    w_applied = y[S_W_APPLIED:S_W_APPLIED + 6]
    if c.dynamics:
        u_fb = y[S_ROTOR_INPUT:S_ROTOR_INPUT_END]
        if c.feedback == FEEDBACK_MEASURED:      # the rotor state at t_k
            rotor_input(x[c.o_rotors:c.o_rotors + 6], u_fb)
        elif c.feedback == FEEDBACK_MODELLED:    # the controller's rotor model at t_k
            rotor_input(x[c.o_model:c.o_model + 6], u_fb)
        else:                                    # commanded: u_k-1
            for i in range(6):
                u_fb[i] = x[c.o_memory + i]
        matvec(c.F, u_fb, w_applied)
    elif c.o_memory >= 0:  # the plant's effectiveness is not F (S16.11): the nominal F u_k-1
        matvec(c.F, x[c.o_memory:c.o_memory + 6], w_applied)
    else:
        for i in range(W_HELD_END - W_HELD):
            w_applied[i] = x[W_HELD + i]
    if c.o_wrench_delay >= 0:
        delayed = y[S_WRENCH_DELAYED:S_WRENCH_DELAYED_END]
        delay_shift(x, x_next, c.o_wrench_delay, 6, c.d_imu, w_applied, delayed)
        if c.delayed_wrench:
            for i in range(6):
                w_applied[i] = delayed[i]


@small_kernel
def estimate_attitude(k, x, exo, gyro, c, x_next, y):
    """State estimation, first part (S19.5): the pose sensor's step k (its sample of the
    true pose, ``y[S_POSE:]``) and the estimator's attitude part (``R_hat`` of step k in
    ``x_next``)."""
    o, n = c.o_pose, c.n_pose
    pose = y[S_POSE:S_POSE_END]
    pose_sensor_step(k, x[0:3], x[X_R:X_R_END], exo[EXO_N_POSE:EXO_N_POSE_END], c.pose_period,
                     c.pose_latency, x[o:o + n], x_next[o:o + n], pose)
    o = c.o_estimator
    attitude_estimate_step(k, x[o:o + N_ESTIMATOR], gyro, pose, pose[POSE_FRESH],
                           c.sample_time, c.correction_step, c.bias_step,
                           x_next[o:o + N_ESTIMATOR])


@small_kernel
def estimate_position(k, acc_meas, c, x_next, y):
    """State estimation, second part (S19.5): the position filter's step k with the
    world-frame acceleration ``acc_meas``, then the estimate as the fed-back state
    (``y[S_FED_BACK:]``: ``p_hat, v_hat, R_hat`` and the gyro less its bias estimate)."""
    o = c.o_estimator
    pose = y[S_POSE:S_POSE_END]
    est = x_next[o:o + N_ESTIMATOR]
    position_estimate_step(k, est, acc_meas, pose, pose[POSE_FRESH], c.sample_time,
                           c.acc_variance, c.position_variance, est)
    estimator_outputs(est, y[S_OMEGA_MEAS:S_OMEGA_MEAS + 3], y[S_FED_BACK:S_FED_BACK_END])


@small_kernel
def track(ref, x, noisy_feedback, gains, estimated, y):
    """S10 step 2: the state at ``t_k`` and the fed-back state as signals, then the outer
    loop on the reference ``ref`` (24,) with the gains ``(K_p, K_v, K_R, K_Omega)`` (4, 3).

    The fed-back state is the true one (the rate: the gyro with ``noisy_feedback``), or,
    ``estimated``, the estimate ``vehicle_sense`` left there; then the tracking errors of
    the signals (the metrics') are those of the true state (S19.5)."""
    for i in range(N_STATE):
        y[S_P + i] = x[i]
    if not estimated:
        for i in range(S_OMEGA_FB - S_P_FB):
            y[S_P_FB + i] = x[i]
        for i in range(3):
            # both read, then a choice of value: no branch around a load, so the lanes of a
            # block (diagrams.block_engine) stay one vector
            measured, true = y[S_OMEGA_MEAS + i], y[S_OMEGA + i]
            y[S_OMEGA_FB + i] = measured if noisy_feedback else true
    tracking_law(y[S_P_FB:S_P_FB + 3], y[S_V_FB:S_V_FB + 3], y[S_R_FB:S_R_FB + 9],
                 y[S_OMEGA_FB:S_OMEGA_FB + 3], ref, gains[0], gains[1], gains[2], gains[3],
                 y[S_NU:S_NU + 6], y[S_EP:S_EP + 3], y[S_ER:S_ER + 3])
    if estimated:
        tracking_errors(y[S_P:S_P + 3], y[S_R:S_R + 9], ref, y[S_EP:S_EP + 3],
                        y[S_ER:S_ER + 3])


@small_kernel
def paper_sense_and_track(ref, x, exo, mass, drag, bias_acc, bias_gyro, gravity,
                          noisy_feedback, gains, y):
    """S10 steps 1-2 on the paper's vehicle: IMU from ``x_k`` and the held inputs, the
    wrench held over the last step as a signal of step k, outer loop (``track``)."""
    acc = y[S_ACC:S_ACC + 3]
    translational_acceleration(x[0:N_STATE], x[W_HELD:W_HELD_FORCE_END], x[WIND_HELD:WIND_HELD_END],
                               x[DEXT_HELD:DEXT_HELD_END], mass, drag, gravity, acc)
    imu_measure(acc, x[X_OMEGA:X_OMEGA_END], exo[EXO_N_ACC:EXO_N_ACC_END],
                exo[EXO_N_GYRO:EXO_N_GYRO_END], bias_acc, bias_gyro,
                y[S_ACC_MEAS:S_ACC_MEAS + 3], y[S_OMEGA_MEAS:S_OMEGA_MEAS + 3])
    for i in range(W_HELD_END - W_HELD):
        y[S_W_APPLIED + i] = x[W_HELD + i]
    track(ref, x, noisy_feedback, gains, False, y)


@small_kernel
def sense_and_track(k, ref, x, exo, mass, drag, bias_acc, bias_gyro, c, x_next, y):
    """S10 steps 1-2: IMU from ``x_k`` and the held inputs, outer loop on the reference.

    ``k`` is the step, ``ref`` the reference block's (24,) output at ``t_k``
    (``reference_chunk``: the same for every lane, computed once per step). Fills the
    shared signals of ``y`` (``registry.S_*``): state, applied wrench, IMU, fed-back
    state, ``nu``, ``e_p``, ``e_R``; with the vehicle options, also the next state of
    the IMU delay lines and of the state estimation in ``x_next``.
    """
    if c.vehicle:
        acc = y[S_ACC:S_ACC + 3]
        translational_acceleration(x[0:N_STATE], x[W_HELD:W_HELD_FORCE_END],
                                   x[WIND_HELD:WIND_HELD_END], x[DEXT_HELD:DEXT_HELD_END],
                                   mass, drag, c.gravity, acc)
        vehicle_sense(k, x, exo, acc, bias_acc, bias_gyro, c, x_next, y)
        track(ref, x, c.noisy_feedback, c.gains, c.estimation, y)
    else:
        paper_sense_and_track(ref, x, exo, mass, drag, bias_acc, bias_gyro, c.gravity,
                              c.noisy_feedback, c.gains, y)


@small_kernel
def allocate(c, y):
    """S10 step 4, first part: ``u = F^-1 w``; True when the box allocation must correct
    it (rotor limits on and ``u`` outside the box: ``allocate_in_box``)."""
    matvec(c.F_inv, y[S_W:S_W + 6], y[S_U:S_U + 6])
    return c.limits and not in_box(y[S_U:S_U + 6], c.box_lower, c.box_upper)


@small_kernel
def allocate_in_box(c, box_work, box_status, pattern, y):
    """The box allocation of ``u`` (S16) from the unconstrained ``u`` outside the box that
    ``allocate`` left (together: ``blocks.rotors.box_allocate``), started from the lane's
    bound rotors of its last solve, ``pattern`` (``blocks.rotors.warm_box_solve``: the same
    solution)."""
    warm_box_solve(c.box_A, c.box_weights, c.box_lower, c.box_upper, y[S_W:S_W + 6],
                   y[S_U:S_U + 6], box_work, box_status, pattern)


@small_kernel
def vehicle_drive(x, c, x_next, y):
    """Command delay and rotors under the vehicle options (S16), from the allocation's
    ``u``; writes the wrench the plant holds over the step into ``x_next``: its true
    effectiveness ``c.F_plant`` (S16.11; ``F`` unless an option changes it) times the
    rotor inputs it receives."""
    u = y[S_U:S_U + 6]
    command = y[S_COMMAND:S_COMMAND_END]
    if c.d_cmd > 0:
        delay_shift(x, x_next, c.o_cmd, 6, c.d_cmd, u, command)
    else:
        for i in range(6):
            command[i] = u[i]
    w_applied = x_next[W_HELD:W_HELD_END]
    if c.dynamics:
        u_mean = y[S_ROTOR_INPUT:S_ROTOR_INPUT_END]
        o = c.o_rotors
        k = c.rotor
        rotor_step(x[o:o + 6], command, k[0, 0], k[0, 1], k[0, 2], k[0, 3], x_next[o:o + 6],
                   u_mean)
        if c.feedback == FEEDBACK_MODELLED:
            o = c.o_model
            rotor_model_step(x[o:o + 6], command, k[1, 0], k[1, 1], k[1, 2], k[1, 3],
                             x_next[o:o + 6], y[S_MODEL_INPUT:S_MODEL_INPUT_END])
        elif c.feedback == FEEDBACK_COMMANDED:
            for i in range(6):
                x_next[c.o_memory + i] = u[i]
        matvec(c.F_plant, u_mean, w_applied)
    else:
        matvec(c.F_plant, command, w_applied)
        if c.o_memory >= 0:  # the command the plant received, for the laws' F u_k-1
            for i in range(6):
                x_next[c.o_memory + i] = command[i]


@small_kernel
def vehicle_actuate(x, c, box_work, box_status, x_next, y):
    """Allocation (``allocate``, then ``allocate_in_box`` where the limits bind), command
    delay and rotors (``vehicle_drive``) under the vehicle options (S16)."""
    if allocate(c, y):
        allocate_in_box(c, box_work, box_status, box_work[BOX_PATTERN_ROW], y)
    vehicle_drive(x, c, x_next, y)


@small_kernel
def fly(x, exo, mass, inertia, inertia_inv, drag, r_cp, gravity, sample_time, work, x_next):
    """S10 step 5: the plant step under the wrench ``x_next[W_HELD:]``, and the wind and
    external wrench it held."""
    plant_step(x[0:N_STATE], x_next[W_HELD:W_HELD_END], exo[EXO_V_WIND:EXO_V_WIND_END],
               exo[EXO_D_EXT:EXO_D_EXT_END], mass, inertia, inertia_inv, drag, r_cp, gravity,
               sample_time, work, x_next[0:N_STATE])
    for i in range(WIND_HELD_END - WIND_HELD):
        x_next[WIND_HELD + i] = exo[EXO_V_WIND + i]
    for i in range(DEXT_HELD_END - DEXT_HELD):
        x_next[DEXT_HELD + i] = exo[EXO_D_EXT + i]


@small_kernel
def paper_allocate_and_fly(x, exo, mass, inertia, inertia_inv, drag, F_inv, F, r_cp, gravity,
                           sample_time, work, x_next, y):
    """S10 steps 4-5 on the paper's vehicle: ``u = F^-1 w``, applied wrench ``F u``, plant
    step (``fly``)."""
    matvec(F_inv, y[S_W:S_W + 6], y[S_U:S_U + 6])
    matvec(F, y[S_U:S_U + 6], x_next[W_HELD:W_HELD_END])
    fly(x, exo, mass, inertia, inertia_inv, drag, r_cp, gravity, sample_time, work, x_next)


@small_kernel
def drive_and_fly(x, exo, mass, inertia, inertia_inv, drag, c, work, x_next, y):
    """S10 steps 4-5 after the allocation under the vehicle options: ``vehicle_drive``,
    then the plant step (``fly``), as ``allocate_and_fly`` runs them (the lane blocks
    allocate first, for all their lanes)."""
    vehicle_drive(x, c, x_next, y)
    fly(x, exo, mass, inertia, inertia_inv, drag, c.r_cp, c.gravity, c.sample_time, work,
        x_next)


@small_kernel
def allocate_and_fly(x, exo, mass, inertia, inertia_inv, drag, c, work, box_work, box_status,
                     x_next, y):
    """S10 steps 4-5: ``u = F^-1 w``, applied wrench ``F u``, plant step, held inputs
    (with the vehicle options: ``vehicle_actuate``, then ``fly``)."""
    if c.vehicle:
        vehicle_actuate(x, c, box_work, box_status, x_next, y)
        fly(x, exo, mass, inertia, inertia_inv, drag, c.r_cp, c.gravity, c.sample_time, work,
            x_next)
    else:
        paper_allocate_and_fly(x, exo, mass, inertia, inertia_inv, drag, c.F_inv, c.F, c.r_cp,
                               c.gravity, c.sample_time, work, x_next, y)


@small_kernel
def accumulate_metrics(k, k_ss, c, y, u_dem, x_next, sums):
    """Add step k to the lane's metric sums ``sums``: the S12 sums, then the rotor-input
    sums (``metrics``) of the demand ``u_dem``, the applied input ``y[S_U:]`` and the
    wrench the plant holds over the step (``x_next[W_HELD:]``)."""
    w = y[S_W:S_W + 6]
    accumulate_step(sums, k, k_ss, y[S_EP:S_EP + 3], y[S_ER:S_ER + 3], w)
    accumulate_vehicle_step(sums[N_SUMS:], k, k_ss, w, u_dem, y[S_U:S_U + 6],
                            x_next[W_HELD:W_HELD_END], c.metric_lower, c.metric_upper,
                            c.metric_u_max, c.limits)


@small_kernel
def accumulate_lane(k, k_ss, c, y, x_next, work, sums):
    """``accumulate_metrics`` with the demand ``F^-1 w``: the allocation's own ``u`` when
    the limits are off (the same numbers), else computed into ``work`` (scratch: the
    plant's, free again after its step)."""
    if c.limits:
        u_dem = work[0, 0:6]
        demanded_input(c.F_inv, y[S_W:S_W + 6], u_dem)
        accumulate_metrics(k, k_ss, c, y, u_dem, x_next, sums)
    else:
        accumulate_metrics(k, k_ss, c, y, y[S_U:S_U + 6], x_next, sums)


@small_kernel
def divergence_sum(x_next, n_states, y):
    """The sum of the next state and the wrench: not finite when one of them is not."""
    s = 0.0
    for i in range(n_states):
        s += x_next[i]
    for i in range(6):
        s += y[S_W + i]
    return s


@small_kernel
def keep_wrench(j, y, w_slot, w_chunk):
    """The lane's wrench of chunk step j into ``w_chunk[w_slot, j]`` (``w_slot >= 0``)."""
    for i in range(6):
        w_chunk[w_slot, j, i] = y[S_W + i]


@small_kernel
def record_step(k, n_own, y, slot, record_every, records):
    """The lane's signals of step k into its record ``slot`` (``>= 0``), every
    ``record_every``-th step."""
    if slot >= 0 and k % record_every == 0:
        row = k // record_every
        for i in range(N_COMMON):
            records[slot, row, i] = y[i]
        for i in range(n_own):
            records[slot, row, N_COMMON + i] = y[S_OWN + i]


@small_kernel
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


@kernel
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


@small_kernel
def is_diverged(s, y):
    """Divergence: a non-finite ``divergence_sum`` ``s``, or ``|p| > 100 m``."""
    p2 = y[S_P] ** 2 + y[S_P + 1] ** 2 + y[S_P + 2] ** 2
    return not math.isfinite(s) or p2 > DIVERGENCE_RADIUS ** 2


@small_kernel
def finish_step(k, k_ss, j, n_states, n_own, c, x_next, y, work, sums, ref_slot, pair,
                w_ref, pair_sums, slot, record_every, records):
    """Metric sums (``accumulate_lane``), ``RMS_dw`` sums and recording
    (``pair_and_record``); True when the lane diverged at step k (``is_diverged``,
    checked every step: cheap)."""
    accumulate_lane(k, k_ss, c, y, x_next, work, sums)
    pair_and_record(k, j, n_own, y, ref_slot, pair, w_ref, pair_sums, slot, record_every,
                    records)
    return is_diverged(divergence_sum(x_next, n_states, y), y)


def reference_chunk(k0, n, c, out):
    """The reference (S7, S18) of steps ``k0 .. k0 + n - 1`` into ``out[:n]`` (n, 24): the
    kernel every lane would call, at the same ``t_k = k Ts``, so the same numbers
    (``blocks.references.fill_reference`` on the packed path ``c.reference``; the paper's
    Lissajous is ``blocks.reference.lissajous`` as before)."""
    fill_reference(k0, n, c.sample_time, c.reference, out)
