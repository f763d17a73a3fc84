# The driver's safety layer: whether it holds the valves closed, and whether the controllers must hold.
# Published by the driver on `safety_state` whenever any field but the stamp changes: reliable,
# transient-local, depth 1, so a node that starts late is handed the state in force.
# Stamp: the newest sample t_k the driver had published when the state changed (the valves follow the new
# state from the next period on).
std_msgs/Header header

# Causes of a stop (`cause`). 0 = none: the last accepted command is applied.
uint8 CAUSE_NONE=0
# The e-stop input said true (latched until estop_reset).
uint8 CAUSE_ESTOP=1
# Heartbeat mode: the e-stop input was not heard for `estop_heartbeat` seconds (latched).
uint8 CAUSE_ESTOP_HEARTBEAT=2
# The measured contact force exceeded `force_limit` (latched).
uint8 CAUSE_FORCE_LIMIT=3
# No accepted valve command for `watchdog_timeout` seconds after commands had flowed (clears by itself
# with the next accepted command).
uint8 CAUSE_WATCHDOG=4
# No valve command accepted since the driver started (the valves stay closed; nothing to hold).
uint8 CAUSE_NO_COMMAND=5

# True while the driver applies 0 V on every valve.
bool valves_closed

# True while a stop holds (a latched stop, or a watchdog trip after commands had flowed): every controller
# keeps its integrators, references and filter state at the values in force and answers each sample with
# its output in force, so the arm resumes from where it stopped after the reset.
bool hold

# One of the CAUSE_* constants.
uint8 cause

# Why, for people (e.g. "contact force 2512 N above the limit 2500 N").
string reason

# True for a stop that only estop_reset clears.
bool latched

# True while the e-stop input is asserted (its last message said true): estop_reset is refused meanwhile.
bool estop_asserted

# Stops since the driver started (latched stops and watchdog trips after commands had flowed).
uint32 stops

# The limits in force: read-only parameters of the driver, bounded at start.
# Valve voltage limit [V].
float64 voltage_limit
# Contact force that latches a stop [N].
float64 force_limit
# Wall time without an accepted command before the valves close [s].
float64 watchdog_timeout
# Oldest sample a realtime command may answer, on the driver's clock [s].
float64 command_max_age
# Heartbeat period the e-stop input must keep [s]; 0 = heartbeat mode off.
float64 estop_heartbeat
