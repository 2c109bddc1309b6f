# Obstacles that appear and vanish during a flight (/world_updates, reliable). The planner, the
# trajectory server and the simulator each apply the updates in stamp order (a late one is put in
# its place). An update that cannot be applied (an unknown name to remove, a name taken, a
# malformed block) is refused, with the reason on /planner/status, and the world stays as it was.
#
# header.stamp    the sim time the update takes effect at. header.frame_id "map".

std_msgs/Header header

Block[] add_blocks       # blocks to add (after the removals)
string[] remove_blocks   # names of blocks to remove
