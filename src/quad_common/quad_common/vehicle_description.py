"""The vehicle description: one vehicle for the whole graph (no rclpy).

The simulator publishes the YAML of its VehicleParams on /vehicle_description (std_msgs/String,
latched), the way robot_state_publisher publishes robot_description. The controller and the
trajectory server compare it with their own vehicle and refuse to fly on a mismatch, naming each
field that differs, so that a sim flying one vehicle and a controller tuned for another never
start without a word.
"""
from quad_config.fields import ConfigError
from quad_model.vehicle import VehicleParams


class VehicleCheck:
    """A node's own vehicle against the latest description received (none yet at first)."""

    def __init__(self, own: VehicleParams):
        self.own = own
        self.received = False
        self.problem = ''
        """'' while the description matches (or none came yet), else why it does not"""

    @property
    def matches(self) -> bool:
        return self.received and not self.problem

    def update(self, text: str) -> str:
        """Compare with a received description; returns (and keeps) the problem, '' if none."""
        self.received = True
        try:
            simulated = VehicleParams.from_description(text, '/vehicle_description')
        except ConfigError as error:
            self.problem = f'unusable /vehicle_description: {error}'
            return self.problem
        differences = self.own.differences(simulated)
        self.problem = '' if not differences else (
            f'vehicle mismatch: this node flies {self.own.name or "its vehicle"}, the simulator '
            f'{simulated.name or "another"}; differing fields (ours vs the simulator\'s): '
            + '; '.join(differences))
        return self.problem
