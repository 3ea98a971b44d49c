"""Where the fast engine keeps everything of a lane: every slot declared once (MODEL.md S10).

Each table lists its slots in order as ``(name, size)``; the offsets follow from the
sizes (``SlotTable``), and the names below are read off the tables, never counted:

* ``EXOGENOUS``: one sample of the exogenous inputs of a step (wind, external wrench,
  accelerometer and gyro noise, S11, the pose sensor's noise, S19), ``N_EXO`` floats, the order of
  ``diagrams.loops.EXOGENOUS_INPUTS``;
* ``BODY`` and ``HELD``: the plant block's states (``blocks.plant``), the rigid body
  then what it holds over a step (the applied wrench, wind and external wrench);
* ``SIGNALS``: a lane's signal vector of one step, the common outputs then the engine's
  slots (``registry.ENGINE_SIGNALS``: fed-back state, true acceleration, reference, the
  vehicle options' signals); a law's own signals start at ``S_OWN``;
* ``WORK_ARRAYS``: the scratch arrays of a lane: the plant step's and the box
  allocation's.

Kernels read ``NAME`` (first element) and ``NAME_END`` (one past the last) as integer
constants (numba folds them); Python code reads the slices (``EXOGENOUS.slice(name)``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from indindo.blocks.estimation import (ESTIMATOR_STATES, POSE_SENSOR_OUTPUTS, layout_offsets,
                                       layout_size)
from indindo.blocks.exogenous import EXOGENOUS_SLOTS
from indindo.blocks.plant import N_HELD, N_STATE
from indindo.blocks.rotors import BOX_SIZE, BOX_WORK_ROWS
from indindo.blocks.vehicle import ROTOR_FEEDBACKS

from ..registry import COMMON_OUTPUTS, ENGINE_SIGNALS, FIRST_VEHICLE_SIGNAL, N_COMMON, S_OWN

__all__ = ["SlotTable", "EXOGENOUS", "BODY", "HELD", "SIGNALS", "VEHICLE_SIGNALS", "WORK_ARRAYS",
           "N_EXO", "N_PLANT", "N_REF", "BOX_WORK", "BOX_STATUS", "PLANT_WORK_ROWS",
           "PLANT_WORK_SHAPE", "BOX_WORK_SHAPE", "BOX_STATUS_SHAPE", "BOX_PATTERN_ROW",
           "FEEDBACK_MEASURED", "FEEDBACK_MODELLED", "FEEDBACK_COMMANDED", "EXO_V_WIND",
           "EXO_V_WIND_END", "EXO_D_EXT", "EXO_D_EXT_END", "EXO_N_ACC", "EXO_N_ACC_END",
           "EXO_N_GYRO", "EXO_N_GYRO_END", "EXO_N_POSE", "EXO_N_POSE_END", "X_R", "X_R_END",
           "X_OMEGA", "X_OMEGA_END", "W_HELD", "W_HELD_FORCE_END", "W_HELD_END", "WIND_HELD",
           "WIND_HELD_END", "DEXT_HELD", "DEXT_HELD_END", "S_IMU_RAW_ACC", "S_IMU_RAW_GYRO",
           "S_IMU_RAW_END", "S_IMU_ACC", "S_IMU_GYRO", "S_IMU_END", "N_IMU_ACC", "N_IMU_GYRO",
           "S_COMMAND", "S_COMMAND_END", "S_ROTOR_INPUT", "S_ROTOR_INPUT_END", "S_MODEL_INPUT",
           "S_MODEL_INPUT_END", "S_WRENCH_DELAYED", "S_WRENCH_DELAYED_END", "S_POSE", "S_POSE_END",
           "S_FED_BACK", "S_FED_BACK_END", "POSE_FRESH", "ESTIMATOR", "N_ESTIMATOR", "EST_R_HAT",
           "S_REF_END"]


@dataclass(frozen=True)
class SlotTable:
    """Named slots laid end to end from ``start``, in the order of ``slots`` ``(name, size)``."""

    name: str
    slots: tuple[tuple[str, int], ...]
    start: int = 0

    def __post_init__(self) -> None:
        names = [n for n, _ in self.slots]
        if len(set(names)) != len(names):
            raise ValueError(f"slot table {self.name!r} repeats a name: {names}")
        if any(int(size) != size or size < 1 for _, size in self.slots):
            raise ValueError(f"slot table {self.name!r}: sizes must be integers >= 1, got "
                             f"{self.slots}")

    @property
    def offsets(self) -> dict[str, int]:
        """The first element of every slot."""
        out, offset = {}, self.start
        for name, size in self.slots:
            out[name], offset = offset, offset + size
        return out

    @property
    def width(self) -> int:
        """The number of elements of all the slots."""
        return sum(size for _, size in self.slots)

    @property
    def end(self) -> int:
        """One past the last element of the last slot."""
        return self.start + self.width

    def size(self, name: str) -> int:
        return dict(self.slots)[self._known(name)]

    def offset(self, name: str) -> int:
        return self.offsets[self._known(name)]

    def stop(self, name: str) -> int:
        return self.offset(name) + self.size(name)

    def slice(self, name: str) -> slice:
        return slice(self.offset(name), self.stop(name))

    def _known(self, name: str) -> str:
        if name not in dict(self.slots):
            raise ValueError(f"slot table {self.name!r} has no slot {name!r}; it has "
                             f"{[n for n, _ in self.slots]}")
        return name


#: one sample of the exogenous inputs of a step (S11)
EXOGENOUS = SlotTable("exo", EXOGENOUS_SLOTS)
#: the rigid body's state (``blocks.plant``): position, velocity, attitude, body rate
BODY = SlotTable("body", (("p", 3), ("v", 3), ("R", 9), ("Omega", 3)))
#: what the plant block holds over a step, after the body: the applied wrench (force,
#: torque), wind, external wrench
HELD = SlotTable("held", (("force", 3), ("torque", 3), ("v_wind", 3), ("d_ext", 6)),
                 start=BODY.end)
#: a lane's signal vector of one step, up to the law's own signals (``S_OWN``)
SIGNALS = SlotTable("y", tuple(COMMON_OUTPUTS) + tuple(ENGINE_SIGNALS))
#: the vehicle options' signals (S16): the slots of ``SIGNALS`` from the first of them on
VEHICLE_SIGNALS = SlotTable(
    "vehicle", tuple(ENGINE_SIGNALS[[n for n, _ in ENGINE_SIGNALS].index(FIRST_VEHICLE_SIGNAL):]),
    start=SIGNALS.offset(FIRST_VEHICLE_SIGNAL))
#: rows of the plant step's scratch (``blocks.plant.plant_step``: k1 .. k4 and the trial
#: state), each ``N_STATE`` long
PLANT_WORK_ROWS = 5
#: the row of a lane's ``box_work`` after the solve's scratch: the rotors its last box
#: solve ended bound (``blocks.rotors.warm_box_solve``), kept from step to step
BOX_PATTERN_ROW = BOX_WORK_ROWS
#: the scratch arrays of a lane, by name: shape and dtype (the plant step's, and the
#: box allocation's ``work`` rows, then its pattern row, and ``status`` entries,
#: ``blocks.rotors.box_allocate``)
WORK_ARRAYS = {"work": ((PLANT_WORK_ROWS, N_STATE), np.float64),
               "box_work": ((BOX_PATTERN_ROW + 1, BOX_SIZE), np.float64),
               "box_status": ((2 * BOX_SIZE,), np.int64)}

N_EXO = EXOGENOUS.width
N_PLANT = HELD.end
N_REF = SIGNALS.size("ref")
PLANT_WORK_SHAPE = WORK_ARRAYS["work"][0]
BOX_WORK_SHAPE, BOX_STATUS_SHAPE = WORK_ARRAYS["box_work"][0], WORK_ARRAYS["box_status"][0]
BOX_WORK, BOX_STATUS = BOX_WORK_SHAPE[0], BOX_STATUS_SHAPE[0]

EXO_V_WIND, EXO_V_WIND_END = EXOGENOUS.offset("v_wind"), EXOGENOUS.stop("v_wind")
EXO_D_EXT, EXO_D_EXT_END = EXOGENOUS.offset("d_ext"), EXOGENOUS.stop("d_ext")
EXO_N_ACC, EXO_N_ACC_END = EXOGENOUS.offset("n_acc"), EXOGENOUS.stop("n_acc")
EXO_N_GYRO, EXO_N_GYRO_END = EXOGENOUS.offset("n_gyro"), EXOGENOUS.stop("n_gyro")
EXO_N_POSE, EXO_N_POSE_END = EXOGENOUS.offset("n_pose"), EXOGENOUS.stop("n_pose")
X_R, X_R_END = BODY.offset("R"), BODY.stop("R")
X_OMEGA, X_OMEGA_END = BODY.offset("Omega"), BODY.stop("Omega")
W_HELD, W_HELD_FORCE_END, W_HELD_END = (HELD.offset("force"), HELD.stop("force"),
                                        HELD.stop("torque"))
WIND_HELD, WIND_HELD_END = HELD.offset("v_wind"), HELD.stop("v_wind")
DEXT_HELD, DEXT_HELD_END = HELD.offset("d_ext"), HELD.stop("d_ext")
S_REF_END = SIGNALS.stop("ref")
S_IMU_RAW_ACC, S_IMU_RAW_GYRO = (VEHICLE_SIGNALS.offset("imu_raw_acc"),
                                 VEHICLE_SIGNALS.offset("imu_raw_gyro"))
S_IMU_RAW_END = VEHICLE_SIGNALS.stop("imu_raw_gyro")
S_IMU_ACC, S_IMU_GYRO = VEHICLE_SIGNALS.offset("imu_acc"), VEHICLE_SIGNALS.offset("imu_gyro")
S_IMU_END = VEHICLE_SIGNALS.stop("imu_gyro")
N_IMU_ACC, N_IMU_GYRO = VEHICLE_SIGNALS.size("imu_acc"), VEHICLE_SIGNALS.size("imu_gyro")
S_COMMAND, S_COMMAND_END = VEHICLE_SIGNALS.offset("command"), VEHICLE_SIGNALS.stop("command")
S_ROTOR_INPUT, S_ROTOR_INPUT_END = (VEHICLE_SIGNALS.offset("rotor_input"),
                                    VEHICLE_SIGNALS.stop("rotor_input"))
S_WRENCH_DELAYED, S_WRENCH_DELAYED_END = (VEHICLE_SIGNALS.offset("wrench_delayed"),
                                          VEHICLE_SIGNALS.stop("wrench_delayed"))
S_POSE, S_POSE_END = VEHICLE_SIGNALS.offset("pose"), VEHICLE_SIGNALS.stop("pose")
#: the pose signal's arrival flag, within it (``estimation.POSE_SENSOR_OUTPUTS``)
POSE_FRESH = layout_offsets(POSE_SENSOR_OUTPUTS)["pose_fresh"]
#: the estimator's state (``estimation.ESTIMATOR_STATES``): its size and where ``R_hat`` is
ESTIMATOR = SlotTable("estimator", ESTIMATOR_STATES)
N_ESTIMATOR, EST_R_HAT = ESTIMATOR.width, ESTIMATOR.offset("R_hat")
#: the fed-back state (``registry.FED_BACK_SIGNALS``), end to end: the estimator's outputs
S_FED_BACK, S_FED_BACK_END = SIGNALS.offset("p_fb"), SIGNALS.stop("Omega_fb")
#: the modelled rotors' mean input: scratch in the raw IMU's slots, free once the IMU is
#: read (sensing comes before the actuation of a step)
S_MODEL_INPUT, S_MODEL_INPUT_END = S_IMU_RAW_ACC, S_IMU_RAW_END

#: the codes of ``Shared.feedback``: the rotor-speed feedback's place in ``ROTOR_FEEDBACKS``
FEEDBACK_MEASURED = ROTOR_FEEDBACKS.index("measured")
FEEDBACK_MODELLED = ROTOR_FEEDBACKS.index("modelled")
FEEDBACK_COMMANDED = ROTOR_FEEDBACKS.index("commanded")

if SIGNALS.size("pose") != layout_size(POSE_SENSOR_OUTPUTS):
    raise ImportError("the pose signal does not match estimation.POSE_SENSOR_OUTPUTS")
if HELD.width != N_HELD or BODY.width != N_STATE:
    raise ImportError(f"the plant's layout ({BODY.width} + {HELD.width} states) does not match "
                      f"blocks.plant ({N_STATE} + {N_HELD})")
if SIGNALS.offset(ENGINE_SIGNALS[0][0]) != N_COMMON or SIGNALS.end != S_OWN:
    raise ImportError("the signal layout does not match registry.N_COMMON / S_OWN")
