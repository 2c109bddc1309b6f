# The inflated 3-D occupancy map of the world (/occupancy_map, latched): built once by quad_planner
# and shared with every node that checks collisions, so resolution and margin have one home.
# Republished after every world update (`version` counts the updates applied); a receiver applies
# the later /world_updates itself, to the blocks listed here.
#
# header.stamp    when this version of the map was made, on the planner's clock.
# header.frame_id "map" (ENU, z up).
#
# Voxel (i, j, k) spans low + (i, j, k) * resolution to low + (i + 1, j + 1, k + 1) * resolution,
# low = (bounds[0], bounds[2], bounds[4]). It is occupied when it overlaps a block or its centre
# lies within `margin` of one (or outside the bounds, at far faces that are not a whole number of
# voxels). `occupied` holds one bit per voxel, C order (x slowest, z fastest), most significant
# bit first: numpy.packbits(occupied.ravel()), ceil(nx * ny * nz / 8) bytes.

std_msgs/Header header

float64 resolution     # [m] voxel edge
float64 margin         # [m] the blocks are inflated by this
float64[6] bounds      # [m] xmin, xmax, ymin, ymax, zmin, zmax the grid covers
uint32[3] shape        # voxels along x, y, z
uint8[] occupied       # bit-packed occupancy, layout above
uint32 version         # world updates applied since the map was built (0: as built)
string source          # where the world came from (the world file)
Block[] blocks         # the world's blocks now, so that a receiver can apply the next updates
