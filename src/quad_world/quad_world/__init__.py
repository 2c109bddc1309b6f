"""quad_world: the world the vehicle flies in (pure: no ROS).

`world`: World, Block and the world-file loader; `occupancy`: the inflated OccupancyMap;
`kernels`: its compiled kernels (numba): the inflation of blocks into the grid, and the segment
tests shared by the planner's pruning and the trajectory's collision check.
"""
