"""The fast engine's parameters: what every lane of a batch shares (``Shared``, packed from
one ``Settings``) and what each lane has of its own (``Lanes``) (MODEL.md S10, S16)."""
from __future__ import annotations

import functools
from collections import namedtuple
from typing import Sequence

import numpy as np

from indindo.blocks.allocation import allocation_inverse, allocation_matrix
from indindo.blocks.estimation import estimator_constants, layout_size, pose_sensor_states
from indindo.blocks.parameters import Case, Settings
from indindo.blocks.plant import RigidBody
from indindo.blocks.references import pack_reference
from indindo.blocks.rotors import BoxAllocator, rotor_constants
from indindo.blocks.tracking import gain_arrays
from indindo.blocks.vehicle import ROTOR_FEEDBACKS

from .. import registry
from ..loops import vehicle_blocks
from ..metrics import rotor_box
from .layout import FEEDBACK_MEASURED, N_PLANT

__all__ = ["Shared", "Lanes", "STRUCTURE_FIELDS", "UNIFORM_FIELDS", "SCALAR_FIELDS",
           "shared_parameters", "for_law", "vehicle_offsets", "lane_parameters"]

#: Parameters shared by every lane of a batch (one ``Settings``); ``F_plant`` the plant's
#: true control effectiveness (``F`` unless an option changes it, S16.11); after it the
#: vehicle options (S16): flags, box-allocation constants, delays in samples, rotor
#: constants ``(phi, m1, m2, tau/Ts)`` of the true (row 0) and the modelled (row 1)
#: rotors, the feedback code (``layout.FEEDBACK_*``), the lane-state offsets of the
#: vehicle blocks (-1 when absent; ``o_wrench_delay`` the applied wrench's delay line of
#: matched IMU latency, ``d_imu`` samples), whether the law reads the delayed applied
#: wrench (``delayed_wrench``: a law that reads the IMU, under matched IMU latency; the
#: one field that depends on the law), and the box of the rotor-input metrics
#: (``metrics.rotor_box``: the limits in force, else the reference box); then state
#: estimation (S19): on or off, the lane-state offsets and sizes of the pose sensor and
#: of the estimator, the sensor's period and latency [loop samples] and the estimator's
#: constants ``q``, ``r = sigma_p^2``, ``kappa``, ``kappa_I``
#: (``estimation.estimator_constants``).
Shared = namedtuple("Shared", "noisy_feedback sample_time gravity gains reference r_cp F F_inv "
                              "F_plant vehicle limits box_A box_weights box_lower box_upper "
                              "specific_force d_imu d_cmd dynamics feedback rotor "
                              "o_acc_delay o_gyro_delay o_cmd o_rotors o_model o_memory "
                              "o_wrench_delay delayed_wrench "
                              "metric_lower metric_upper metric_u_max "
                              "estimation o_pose n_pose o_estimator pose_period pose_latency "
                              "acc_variance position_variance correction_step bias_step")
#: The fields of ``Shared`` that decide a step's structure: which branches of the step
#: functions run and where the vehicle blocks keep their states. The lane blocks
#: (``diagrams.block_engine``) compile them in as constants, so a block's step has no
#: branch on them.
STRUCTURE_FIELDS = ("vehicle", "limits", "specific_force", "d_imu", "d_cmd", "dynamics",
                    "feedback", "o_acc_delay", "o_gyro_delay", "o_cmd", "o_rotors", "o_model",
                    "o_memory", "o_wrench_delay", "delayed_wrench", "estimation", "o_pose",
                    "n_pose", "o_estimator", "pose_period", "pose_latency")
#: The arrays of ``Shared`` that every lane of a step reads alike: the uniform regions of
#: the lane blocks (the reference is computed once per step, outside them).
UNIFORM_FIELDS = ("gains", "r_cp", "F", "F_inv", "F_plant", "box_A", "box_weights",
                  "box_lower", "box_upper", "rotor", "metric_lower", "metric_upper")
#: The fields of ``Shared`` the lane blocks read as they are (scalars, and the reference).
SCALAR_FIELDS = ("noisy_feedback", "sample_time", "gravity", "reference", "metric_u_max",
                 "acc_variance", "position_variance", "correction_step", "bias_step")
if sorted(STRUCTURE_FIELDS + UNIFORM_FIELDS + SCALAR_FIELDS) != sorted(Shared._fields):
    raise ImportError("STRUCTURE_FIELDS, UNIFORM_FIELDS and SCALAR_FIELDS must split the "
                      "fields of Shared")
#: Per-lane arrays: controller index (registry order), true plant, sensor biases.
Lanes = namedtuple("Lanes", "controller mass inertia inertia_inv drag bias_acc bias_gyro")


def shared_parameters(settings: Settings, controller: str | None = None) -> Shared:
    """Pack the settings into the compiled step's shared parameters, for the lanes of
    ``controller`` (a registered key): under matched IMU latency (S16.4) a law that reads
    the IMU reads the delayed applied wrench (``delayed_wrench``). ``controller`` None:
    the parameters of such a law (on the paper's vehicle, and without matched latency,
    every law's)."""
    c = _settings_parameters(settings)
    return c if controller is None else for_law(c, controller)


def for_law(c: Shared, controller: str) -> Shared:
    """The shared parameters ``c`` (``shared_parameters(settings)``) for the lanes of
    ``controller``: ``delayed_wrench`` only if the law reads the IMU."""
    if not c.delayed_wrench:
        return c
    return c._replace(delayed_wrench=registry.get(controller).reads_imu)


def _settings_parameters(settings: Settings) -> Shared:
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
    feedback = FEEDBACK_MEASURED
    if dynamics is not None:
        rotor[0] = rotor_constants(dynamics.time_constant, Ts)
        rotor[1] = rotor_constants(dynamics.model_time_constant, Ts)
        feedback = ROTOR_FEEDBACKS.index(dynamics.feedback)
    return Shared(
        noisy_feedback=bool(settings.options.noisy_state_feedback),
        sample_time=float(Ts), gravity=float(settings.platform.gravity),
        gains=np.array(gain_arrays(settings.gains)),
        reference=pack_reference(settings),
        r_cp=np.asarray(settings.options.center_of_pressure, dtype=float),
        F=F, F_inv=allocation_inverse(F), F_plant=vehicle.plant_effectiveness(settings.platform),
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
        o_wrench_delay=offsets.get("wrench_delay", -1),
        delayed_wrench="wrench_delay" in offsets,
        metric_lower=metric_box.lower, metric_upper=metric_box.upper,
        metric_u_max=metric_box.u_max, **_estimation_parameters(settings, offsets))


def _estimation_parameters(settings: Settings, offsets: dict[str, int]) -> dict:
    """The state-estimation fields of ``Shared`` (S19; zeros and -1 when it is off)."""
    estimation = settings.vehicle.state_estimation
    if estimation is None:
        return dict(estimation=False, o_pose=-1, n_pose=0, o_estimator=-1, pose_period=1,
                    pose_latency=0, acc_variance=0.0, position_variance=0.0,
                    correction_step=0.0, bias_step=0.0)
    Ts = settings.sample_time
    _, q, r, kappa, kappa_i = estimator_constants(estimation, Ts)
    sensor = estimation.sensor
    return dict(estimation=True, o_pose=offsets["pose_sensor"],
                n_pose=layout_size(pose_sensor_states(sensor, Ts)),
                o_estimator=offsets["estimator"], pose_period=sensor.period_samples(Ts),
                pose_latency=int(sensor.latency_samples), acc_variance=q,
                position_variance=r, correction_step=kappa, bias_step=kappa_i)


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
