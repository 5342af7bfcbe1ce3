"""The MAVLink protocol layer shared by the SITL, the flight controller and the ground-station
tools: the UDP endpoint, the HIL payloads, the frame conventions, signing, the parameter
protocol, and the identities (ports, ids, sensor bits, rotor names, home point).

It imports neither the vehicle model nor Numba, so a process that only speaks MAVLink (the
flight controller, a ground station, a user's test) starts in a fraction of a second. Everything
above it (sitl, flight_controller, gcs_tools) may import it; it imports none of them.
"""

__version__ = "0.1.0"  # the project's version (pyproject.toml), once for every process
