"""Topic and service names of the hydro graph (docs/driver.md, docs/graph.md): the one place they are spelled.

Every name is relative, so a node's namespace and ``--ros-args -r old:=new`` remaps apply to it.
"""

from __future__ import annotations

from typing import Final

JOINT_NAMES: Final = ("joint_1", "joint_2", "joint_3")

# Driver (hydro_sim or a hardware driver) outputs
JOINT_STATES: Final = "joint_states"  # sensor_msgs/msg/JointState
WRENCH: Final = "force_torque_sensor_broadcaster/wrench"  # geometry_msgs/msg/WrenchStamped
ACTUATOR_STATES: Final = "actuator_states"  # hydro_msgs/msg/ActuatorState
DIAGNOSTICS: Final = "diagnostics"  # diagnostic_msgs/msg/DiagnosticArray
SAFETY_STATE: Final = "safety_state"  # hydro_msgs/msg/SafetyState (driver output, on change)
CLOCK: Final = "/clock"  # rosgraph_msgs/msg/Clock (absolute: ROS time source)

# Driver inputs
VALVE_COMMAND: Final = "valve_command"  # hydro_msgs/msg/ValveCommand
ESTOP: Final = "estop"  # std_msgs/msg/Bool, True latches the valves closed
ESTOP_RESET: Final = "estop_reset"  # std_srvs/srv/Trigger
HEARTBEAT: Final = "heartbeat"  # std_msgs/msg/Header

# Controller chain (thesis Fig. 4.1)
TASK_REFERENCE: Final = "task_reference"  # hydro_msgs/msg/CartesianReference: X_r, F_r of the task
POSITION_REFERENCE: Final = "position_reference"  # hydro_msgs/msg/CartesianReference: modifier output
JOINT_SETPOINT: Final = "joint_setpoint"  # hydro_msgs/msg/JointSetpoint: impedance filter output
CONTROLLER_DIAGNOSTICS: Final = "controller_diagnostics"  # hydro_msgs/msg/ControllerDiagnostics
ENVIRONMENT_ESTIMATE: Final = "environment_estimate"  # hydro_msgs/msg/EnvironmentEstimate
IDENTIFY_ENVIRONMENT: Final = "identify_environment"  # hydro_msgs/srv/IdentifyEnvironment

# The arm for a viewer (hydro_bringup robot_state; docs/live.md)
TF: Final = "tf"  # tf2_msgs/msg/TFMessage: base_link … tool0, force_sensor, plate (hydro.plant.frames)
ROBOT_DESCRIPTION: Final = "robot_description"  # std_msgs/msg/String: the URDF (transient-local, once)
CONTACT_FORCE: Final = "contact_force"  # visualization_msgs/msg/Marker: the force, an arrow at the tool

#: What a driver publishes by the contract (docs/driver.md), with the message types: the recorder reads these
#: from its start, before any driver is there, so it matches a volatile driver as early as the controllers.
DRIVER_OUTPUTS: Final = {
    JOINT_STATES: "sensor_msgs/msg/JointState",
    WRENCH: "geometry_msgs/msg/WrenchStamped",
    ACTUATOR_STATES: "hydro_msgs/msg/ActuatorState",
    DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray",
    SAFETY_STATE: "hydro_msgs/msg/SafetyState",
}
