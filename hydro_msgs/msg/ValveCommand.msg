# Servo-valve control voltages, one per joint: what the controller asks the driver to apply.
# The driver saturates each entry at +/-3 V (thesis ch. 3.1) and reports the applied value in ActuatorState.
# Stamp: the sample time t_k of the joint state this command was computed from (lockstep pairs them).
std_msgs/Header header

# Joint names, in the order of `voltage` (joint_1 waist, joint_2 shoulder, joint_3 extension).
string[] name

# Commanded valve voltage per joint [V]. Positive drives the joint coordinate positive.
float64[] voltage
