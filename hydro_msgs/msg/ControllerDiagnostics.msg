# Internal signals of the joint position controllers, one entry per joint, for monitoring and bags.
std_msgs/Header header

# Control law in use, e.g. "npi", "pi_antiwindup".
string law

# Joint names, in the order of the arrays below.
string[] name

# Position error theta_d - theta per joint: [rad] or [m].
float64[] position_error

# Velocity estimate from the encoder per joint: [rad/s] or [m/s].
float64[] velocity_estimate

# Integral state of the law per joint [V] (contribution to the control voltage).
float64[] integral

# Control voltage before the driver's saturation [V].
float64[] control_voltage

# True where the law's output is at its +/-3 V limit.
bool[] saturated

# Number of times the velocity-error-triggered integral augmentation (thesis eq. 4.11) has fired per joint.
uint32[] augmentation_count
