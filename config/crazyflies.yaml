# The swarm of quad-fly --crazyswarm2 when no crazyflies.yaml is given: Crazyswarm2's own format
# (fileversion 3; its crazyflie/config/crazyflies.yaml has the same fields), read as its servers
# read it (src/quad_crazyswarm/quad_crazyswarm/config.py). Every enabled robot is simulated: the
# 'crazyflie' vehicle preset (config/vehicles/crazyflie.yaml) with the firmware's high-level
# commander on board, on the ground at its initial_position [m] (world frame). The names and
# URIs are Crazyswarm2's defaults (cf231 at ...E7, cf5 at ...05), so that its examples find the
# robots they address by id (swap.py: 231 and 5, the last byte of the URI).
fileversion: 3

robots:
  cf231:
    enabled: true
    uri: radio://0/80/2M/E7E7E7E7E7
    initial_position: [0.0, 0.0, 0.0]
    type: cf21
  cf5:
    enabled: true
    uri: radio://0/80/2M/E7E7E7E705
    initial_position: [0.0, -0.5, 0.0]
    type: cf21
  cf6:
    enabled: false
    uri: radio://0/80/2M/E7E7E7E706
    initial_position: [0.0, 0.5, 0.0]
    type: cf21

robot_types:
  cf21:
    motion_capture:
      tracking: librigidbodytracker
      marker: default_single_marker
      dynamics: default
    big_quad: false
    battery:
      voltage_warning: 3.8  # [V]
      voltage_critical: 3.7 # [V]

all:
  # The rates of the pose and status topics [Hz], as a Crazyflie's default log blocks.
  firmware_logging:
    enabled: true
    default_topics:
      pose:
        frequency: 10
      status:
        frequency: 1
  # Listed as all.params.* and <name>.params.* (kept, not acted on by the simulation).
  firmware_params:
    commander:
      enHighLevel: 1
    stabilizer:
      estimator: 2
      controller: 2
  reference_frame: world
