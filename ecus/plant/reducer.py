"""Single-speed reduction gear of an electric drive (docs/models.md §4), and its TCM ECU.

Overall ratio ``ratio`` (7.05:1 for the study's drives: 94 rpm/mph at the
machine). Torque-speed loss: a constant drag torque at the machine side,
``loss_torque_fraction`` × the machine's maximum torque (1.2 %), acting
against the direction of power flow. Propelling, the wheels get the machine
torque less the drag (never of the other sign); regenerating, the wheels
supply the machine's braking torque plus the drag. With no torque to carry
the gear coasts without loss (as the gearbox's driveline does).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ecus.frames import Frames, Layout
from ecus.params import check_range
from ecus.units import KPH_PER_M_PER_S, RPM_PER_RAD_PER_S


@dataclass(frozen=True)
class ReducerParams:
    ratio: float = 7.05
    loss_torque_fraction: float = 0.012  # drag torque / the machine's maximum torque

    def __post_init__(self) -> None:
        check_range("ratio", self.ratio, lo=0.0, lo_open=True)
        check_range("loss_torque_fraction", self.loss_torque_fraction, lo=0.0, hi=0.5)

    def drag_nm(self, machine_torque_max_nm: float) -> float:
        """The drag torque at the machine (N·m) for a machine of that maximum torque."""
        return self.loss_torque_fraction * machine_torque_max_nm


def wheel_torque_nm(machine_torque_nm: float, drag_nm: float, ratio: float) -> float:
    """Torque at the wheels (N·m) for a machine-side torque, the drag against the power flow."""
    if machine_torque_nm > 0.0:
        return max(machine_torque_nm - drag_nm, 0.0) * ratio
    if machine_torque_nm < 0.0:
        return (machine_torque_nm - drag_nm) * ratio
    return 0.0


def machine_torque_nm(wheel_torque: float, drag_nm: float, ratio: float) -> float:
    """The inverse of ``wheel_torque_nm``: the machine torque giving ``wheel_torque`` (N·m) at the
    wheels; 0 where no machine torque can (a braking torque smaller than the drag)."""
    if wheel_torque > 0.0 or wheel_torque < -drag_nm * ratio:
        return wheel_torque / ratio + drag_nm
    return 0.0


@dataclass
class ReducerState:
    input_j: float = 0.0     # ∫ T_machine·ω_machine dt (signed)
    output_j: float = 0.0    # ∫ T_wheel·ω_wheel dt (signed)
    output_torque_nm: float = 0.0


class ReducerEcu:
    """TCM node of a single-speed drive: wheel torque after the loss, from the machine's reported torque.

    Speeds come from the vehicle speed (the machine turns at v·ratio/r), as for the MCU. Energy is
    booked where the torque acts (see ``McuEcu``): the wheel torque sent at tick k drives body step
    k (VDS's phase comes after the TCM's), so with ``book_where_acting`` each tick books the torques
    of one tick ago at the mean speed of the latest body step it knows (the one they drove).
    """

    node = "TCM"
    period_s = 0.01
    tx: ClassVar[Layout] = {"TCM_Status": ("GearActual", "ShiftInProgress", "OutputTorque", "InputSpeed")}
    rx: ClassVar[Layout] = {"MCU_Status": ("MotorTorque",), "VDS_Status": ("VehicleSpeed",)}

    def __init__(self, params: ReducerParams, machine_torque_max_nm: float, wheel_radius_m: float,
                 book_where_acting: bool = True) -> None:
        self.p = params
        self.drag_nm = params.drag_nm(machine_torque_max_nm)
        self.r = wheel_radius_m
        self.state = ReducerState()
        self._pending = [(0.0, 0.0)] if book_where_acting else []
        self._wheel_prev = 0.0
        self._out: Frames = {"TCM_Status": {"GearActual": 1, "ShiftInProgress": 0}}

    def step(self, t_s: float, rx) -> dict:
        s, dt, ratio = self.state, self.period_s, self.p.ratio
        wheel = rx["VDS_Status"]["VehicleSpeed"] / KPH_PER_M_PER_S / self.r
        t_in = rx["MCU_Status"]["MotorTorque"]
        t_out = s.output_torque_nm = wheel_torque_nm(t_in, self.drag_nm, ratio)
        if self._pending:
            self._pending.append((t_in, t_out))
            (b_in, b_out), w = self._pending.pop(0), 0.5 * (wheel + self._wheel_prev)
        else:
            (b_in, b_out), w = (t_in, t_out), wheel
        self._wheel_prev = wheel
        s.input_j += b_in * w * ratio * dt
        s.output_j += b_out * w * dt
        out = self._out["TCM_Status"]
        out["OutputTorque"] = t_out
        out["InputSpeed"] = wheel * ratio * RPM_PER_RAD_PER_S
        return self._out

    def snapshot(self) -> dict[str, float]:
        s = self.state
        return {"input_j": s.input_j, "output_j": s.output_j, "output_torque_nm": s.output_torque_nm}
