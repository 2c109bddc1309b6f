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
uint32 command_timeouts # control periods that ran without a new command (real time)
float64 real_time_factor  # sim time / wall time since the first step

# The vehicle's failsafe (the Crazyflie's commander watchdog; real time only: in lock-step no
# period runs without its command).
uint8 FAILSAFE_OFF=0             # the last command is in force
uint8 FAILSAFE_LEVELLING=1       # none for command_timeout_s: level attitude at hover thrust
uint8 FAILSAFE_MOTORS_STOPPED=2  # none for motor_stop_timeout_s: motors stopped
uint8 failsafe
float64 command_age_s            # [s of sim time] since the last command took effect
uint32 failsafe_activations      # times the failsafe took over
