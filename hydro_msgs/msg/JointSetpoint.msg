# Desired joint trajectory sample for the joint position controllers (thesis Fig. 4.1: Theta_d).
# Stamp: the sample time t_k it was computed for.
std_msgs/Header header

# Joint names, in the order of the arrays below.
string[] name

# Desired joint positions: revolute joints [rad], prismatic joint [m].
float64[] position

# Desired joint velocities: [rad/s] or [m/s].
float64[] velocity

# Desired joint accelerations: [rad/s^2] or [m/s^2].
float64[] acceleration
