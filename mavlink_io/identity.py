"""Who is who on the links, and where: ports, system and component ids, the home point, rotor
names and the timing constants both ends of the HIL link agree on. Defined once, here."""

from __future__ import annotations

LOOPBACK = "127.0.0.1"

# --- ports (docs/interfaces.md) ------------------------------------------------------------
HIL_PORT = 4560  # the SITL listens; the flight controller sends to it
TRUTH_PORT = 14560  # the SITL's truth stream goes here
GCS_PORTS = (14550, 14540)  # where the flight controller sends its station telemetry
INSTANCE_PORT_STEP = 10  # --instance N moves every default port by 10 N

# --- system and component ids ----------------------------------------------------------------
SYSTEM_ID = 1  # the vehicle: flight controller and SITL alike
FC_COMPONENT_ID = 1  # MAV_COMP_ID_AUTOPILOT1: what ground stations talk to
SITL_COMPONENT_ID = 51  # not 1: the flight controller is component 1 to ground stations
GCS_SYSTEM_ID = 255  # the scripted ground station (MAVProxy's and QGC's usual id)
GCS_COMPONENT_ID = 190  # MAV_COMP_ID_MISSIONPLANNER; its truth-stream socket uses 191

# --- the vehicle ----------------------------------------------------------------------------
ROTOR_NAMES = ("A", "B", "D", "E")  # u_1..u_4 act on these, in this order
ROTOR_RPM_NAMES = tuple(f"RPM_{r}" for r in ROTOR_NAMES)  # the tachometers' NAMED_VALUE_FLOATs
TETHER_TENSION_NAME = "TETHER_T"  # the load cell at C, N
HOME = (28.6024, -81.2001, 30.0)  # the anchor: lat deg, lon deg, alt m AMSL (UCF, Orlando)

# --- the HIL link -----------------------------------------------------------------------------
TORQUE_LIMIT_NM = 1.0  # HIL_ACTUATOR_CONTROLS.controls[i] = u_i / TORQUE_LIMIT_NM, in [-1, 0]
LOCKSTEP_FLAG = 1  # HIL_ACTUATOR_CONTROLS.flags bit: the answer to the step it names
SPIN_S = 0.002  # lockstep answers usually come within this: poll without sleeping first
TRUTH_QUATERNION_HZ = 50.0  # HIL_STATE_QUATERNION to the flight controller (for logs only)
INSTRUMENTS_HZ = 10.0  # the tachometers and the tether load cell


def instance_port(base: int, instance: int, explicit: int | None = None) -> int:
    """An explicitly given port as is; otherwise the default moved by 10 per instance."""
    return explicit if explicit is not None else base + INSTANCE_PORT_STEP * instance
