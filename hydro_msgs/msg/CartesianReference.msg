# Cartesian end-effector reference in the robot base frame (DH frame 0, z up), with the force set-point the
# impedance filter regulates against (thesis eq. 4.1: X_d = M_X X_r + M_F (F_r - F)).
# Used for the task's nominal reference and for a force-reference modifier's output X_r alike.
std_msgs/Header header

# Reference tool position X_r [m].
geometry_msgs/Vector3 position

# Reference tool velocity [m/s].
geometry_msgs/Vector3 velocity

# Reference tool acceleration [m/s^2].
geometry_msgs/Vector3 acceleration

# Desired contact force F_r exerted BY the tool ON the environment, base frame [N]
# (pressing down on a horizontal plate with 1000 N is (0, 0, -1000)).
geometry_msgs/Vector3 force
