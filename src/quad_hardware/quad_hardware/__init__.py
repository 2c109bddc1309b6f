"""quad_hardware: real Crazyflies (above the bring-up; no ROS graph of its own).

`flight`: flying an exported trajectory through cflib (upload, define, arm, take off, start,
land, the emergency stop); `dry_run`: a recording Crazyflie on which cflib's own classes run,
for quad-cf --dry-run and the tests; `flight_export`: every trajectory a recorded flight used,
exported; `cf`: the quad-cf command.
"""
