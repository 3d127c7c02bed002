# Attitude-controller status at one control tick.

# Stamp = simulation time of the control computation.
std_msgs/Header header

# Control law in use: "rate" (rate damping only) or "full_state" (angles and rates).
string mode

# Per body axis x, y, z: true when the commanded torque was clipped to the actuator limit.
bool[3] saturated

# Body rate minus reference rate, as the law takes it (rad/s, B components): omega - omega_R per
# component (attitude_error pseudo_angles, the paper's) or omega - C_BR omega_R (quaternion).
geometry_msgs/Vector3 rate_error

# Attitude error the law acts on, body relative to reference (rad, B components): the pseudo
# Euler angle difference theta - theta_R (pseudo_angles) or 2 vec(q_R^-1 q), the rotation
# vector from R to B to second order (quaternion). NaN for a reference without an angle.
geometry_msgs/Vector3 angle_error

# Commanded body torque before saturation, in B components (N m).
geometry_msgs/Vector3 torque_unsaturated_b

# Control tick index k of this status (count).
uint64 tick
