"""When a flight counts as arrived (no rclpy: the mission and the report use it too)."""
import dataclasses


@dataclasses.dataclass(frozen=True)
class SettleCriteria:
    """When the vehicle counts as arrived, after the trajectory's end."""

    goal_tolerance_m: float = 0.05
    """[m] largest distance to the goal"""
    speed_tolerance_mps: float = 0.05
    """[m/s] largest speed"""
    settle_time_s: float = 0.5
    """[s] sim time both must hold without a break"""
    settle_timeout_s: float = 5.0
    """[s] sim time after the trajectory's end to arrive before the flight counts as failed"""
