"""Who is who on the links, and where: ports, system and component ids, the home point, rotor
names and the timing constants both ends of the HIL link agree on. Defined once, here."""

from __future__ import annotations

LOOPBACK = "127.0.0.1"

# --- ports (docs/interfaces.md) ------------------------------------------------------------
# PX4's multi-vehicle convention: instance N is system 1 + N, its own ports are the defaults
# moved by N, and the station port 14550 is shared: every flight controller SENDS to it (a UDP
# port has one listener: the station), and the station tells the vehicles apart by system id.
HIL_PORT = 4560  # + N: the SITL listens; the flight controller sends to it
TRUTH_PORT = 14560  # + N: the SITL's truth stream goes here
STATION_PORT = 14550  # shared by every instance: QGroundControl, MAVProxy
SCRIPT_PORT = 14540  # + N: MAVSDK and scripts, one vehicle each
GCS_PORTS = (STATION_PORT, SCRIPT_PORT)  # where instance 0 sends its station telemetry
MAX_INSTANCE = 9  # SCRIPT_PORT + N stays below the shared STATION_PORT

# --- system and component ids ----------------------------------------------------------------
SYSTEM_ID = 1  # instance 0's vehicle: flight controller and SITL alike (instance N: 1 + N)
FC_COMPONENT_ID = 1  # MAV_COMP_ID_AUTOPILOT1: what ground stations talk to
SITL_COMPONENT_ID = 51  # not 1: the flight controller is component 1 to ground stations
GCS_SYSTEM_ID = 255  # the scripted ground station (MAVProxy's and QGC's usual id)
GCS_COMPONENT_ID = 190  # MAV_COMP_ID_MISSIONPLANNER; its truth-stream socket uses 191

# --- the vehicle ----------------------------------------------------------------------------
ROTOR_NAMES = ("A", "B", "D", "E")  # u_1..u_4 act on these, in this order
ROTOR_RPM_NAMES = tuple(f"RPM_{r}" for r in ROTOR_NAMES)  # the tachometers' NAMED_VALUE_FLOATs
TETHER_TENSION_NAME = "TETHER_T"  # the load cell at C, N
TRIM_BRAKE_NAMES = tuple(f"TRIM_U{i}" for i in range(1, 5))  # the trim's steady u_1..u_4, Nm
# The SITL's parameters (its truth port and HIL link serve them; the flight controller lists
# them after its own, so their count never changes): name -> allowed range.
SIM_PARAMETERS = {"SIM_WIND_SPD": (0.0, 60.0),  # mean wind speed, m/s
                  "SIM_WIND_DIR": (-360.0, 360.0),  # where it comes FROM, deg from north
                  "SIM_WIND_SHEAR": (0.0, 1.0),  # the power-law wind profile's exponent
                  "SIM_TETHER_FAIL": (0.0, 3.0)}  # 0 none, 1 break, 2 snag, 3 winch runaway
TETHER_FAILURES = ("none", "tether_break", "tether_snag", "winch_runaway")  # SIM_TETHER_FAIL
HOME = (28.6024, -81.2001, 30.0)  # the anchor: lat deg, lon deg, alt m AMSL (UCF, Orlando)

# --- the HIL link -----------------------------------------------------------------------------
TORQUE_LIMIT_NM = 1.0  # HIL_ACTUATOR_CONTROLS.controls[i] = u_i / TORQUE_LIMIT_NM, in [-1, 0]
LOCKSTEP_FLAG = 1  # HIL_ACTUATOR_CONTROLS.flags bit: the answer to the step it names
# Batched lockstep (docs/interfaces.md): a NAMED_VALUE_INT of this name before an answer says
# the flight controller's next tick comes at the first sample at least `value` us later; the
# SITL sends the samples up to that one in one datagram and waits for that answer only.
HIL_NEXT_NAME = "HIL_NEXT"
SPIN_S = 0.002  # lockstep answers usually come within this: poll without sleeping first
TRUTH_QUATERNION_HZ = 50.0  # HIL_STATE_QUATERNION to the flight controller (for logs only)
INSTRUMENTS_HZ = 10.0  # the tachometers and the tether load cell


def instance_port(base: int, instance: int, explicit: int | None = None) -> int:
    """An explicitly given port as is; otherwise the per-instance default moved by N."""
    return explicit if explicit is not None else base + instance


def station_ports(instance: int) -> tuple[int, int]:
    """Where instance N's flight controller sends its telemetry by default: the shared
    station port and its own script port."""
    return STATION_PORT, SCRIPT_PORT + instance


def instance_system_id(instance: int, explicit: int | None = None) -> int:
    """An explicitly given system id as is; otherwise 1 + N."""
    return explicit if explicit is not None else SYSTEM_ID + instance


def instance_error(instance: int) -> str | None:
    """Why an --instance cannot be used, or None."""
    if 0 <= instance <= MAX_INSTANCE:
        return None
    return (f"--instance {instance}: must be in [0, {MAX_INSTANCE}] (instance N's script port "
            f"{SCRIPT_PORT} + N must stay below the shared station port {STATION_PORT}); for "
            f"more vehicles give each its --sysid and explicit ports")


def sysid_error(system_id: int) -> str | None:
    """Why a --sysid cannot be used, or None (0 is MAVLink's broadcast, 255 the stations')."""
    return None if 1 <= system_id <= 254 else f"--sysid {system_id}: must be in [1, 254]"
