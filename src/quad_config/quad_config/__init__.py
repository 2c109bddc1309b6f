"""quad_config: typed, documented configuration for every package of quadflight (pure: no ROS).

`fields`: dataclass fields with units and validation; `files`: YAML, JSON and ROS parameter files;
`paths`: where the shipped configuration (worlds, vehicles, node parameters) is found.
"""
