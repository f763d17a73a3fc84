# State of the hydraulic actuators as the driver measures (or simulates) it.
std_msgs/Header header

# Joint names, in the order of every per-joint array below.
string[] name

# Pressure in chamber A (blind end; flow in drives the joint positive) per joint [Pa].
float64[] chamber_a_pressure

# Pressure in chamber B (rod side) per joint [Pa].
float64[] chamber_b_pressure

# Supply (pump) pressure [Pa].
float64 supply_pressure

# Valve spool displacement per joint [m]; positive opens supply to chamber A.
float64[] spool_position

# Voltage actually applied to each valve after saturation and e-stop/watchdog [V].
float64[] applied_voltage
