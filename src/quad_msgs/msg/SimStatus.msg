# State of quad_sim (/sim/status, latched; published on every change and periodically).
#
# header.stamp    sim time of the state it describes. header.frame_id "map".

std_msgs/Header header

uint8 IDLE=0       # started, no step taken yet
uint8 RUNNING=1
uint8 CRASHED=2    # entered an obstacle or left the world bounds; the vehicle is frozen
uint8 state

bool on_ground          # resting on the world's floor (z minimum)

uint8 MODE_LOCK_STEP=0  # steps when the command for the last published state has arrived
uint8 MODE_REAL_TIME=1  # steps paced by the wall clock
uint8 mode

string message          # human-readable; names the obstacle on a crash, the wait on a timeout

float64 sim_time_s      # [s]
uint64 steps            # control periods simulated
uint32 command_timeouts # control periods in which no command arrived in time (last one held)
float64 real_time_factor  # sim time / wall time since the first step
