"""quad_model: the quadrotor as the other packages see it (pure: no ROS).

`vehicle`: VehicleParams, the presets and the description; `state`: VehicleState; `flat_outputs`:
FlatOutputs and the per-step TrajectoryEvaluator; `polynomial`: PiecewisePolynomial;
`rotations` and `vector3`: the one home of the rotation and quaternion formulas; `separation`:
SeparationModel, the downwash ellipsoid two vehicles of a swarm keep between them.
"""
