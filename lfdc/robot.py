"""The robot model: one description of the team's robots for every stage of lfdc.

The simulator builds their bodies from it, the PD skills take their drive limits from it, the
planners keep robots a planning radius apart, and the compiler's camera profile says how big
the robots it sees are. Defaults are the paper's Hamster-class platform. Another lab's robots
are described by editing these numbers (a scene's ``robot_defaults``, a camera profile's
``robots``), nowhere else.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from lfdc.dsl.vocab import StrictModel

PosFloat = Annotated[float, Field(gt=0)]
# Most robots one scene holds: the table's room and the control loop's rate (bench_world).
MAX_ROBOTS = 10


class RobotModel(StrictModel):
    """A differential-drive robot with a square body and an ArUco marker on top."""

    size_m: PosFloat = Field(default=0.04, description="side of the square body")
    wheel_base_m: PosFloat = Field(default=0.03, description="distance between the wheels")
    max_wheel_speed_mps: PosFloat = Field(default=0.15, description="top speed of either wheel")
    max_wheel_accel_mps2: PosFloat = Field(
        default=1.0, description="how fast a wheel reaches a speed"
    )
    mass_kg: PosFloat = 0.1
    drive_force_n: PosFloat = Field(default=1.2, description="largest traction force on the ground")
    drive_torque_nm: PosFloat = Field(
        default=0.02, description="largest traction torque on the ground"
    )
    proximity_range_m: PosFloat = Field(default=0.10, description="reach of the forward IR sensor")
    marker_side_m: PosFloat = Field(default=0.030, description="side of the ArUco marker on top")
    planning_radius_m: PosFloat = Field(
        default=0.022,
        description="radius the planners keep clear around a robot (marker plate included)",
    )

    @property
    def max_turn_rate_rad_s(self) -> float:
        """Turn rate with the wheels at full speed in opposite directions."""
        return 2.0 * self.max_wheel_speed_mps / self.wheel_base_m


DEFAULT_ROBOT = RobotModel()

__all__ = ["DEFAULT_ROBOT", "MAX_ROBOTS", "RobotModel"]
