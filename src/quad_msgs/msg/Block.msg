# An axis-aligned obstacle box, as a world update adds it (quad_msgs/WorldUpdate).

string name               # identifies the block for a later removal ('' if never removed)
float64[6] extents        # [m] xmin, xmax, ymin, ymax, zmin, zmax in the map frame
std_msgs/ColorRGBA color  # for display (r, g, b in [0, 1]); a = 0: the default colour
