"""The flight controller: a navigation EKF on the HIL sensors, the autopilot core (modes and
the paper's braking PI loops) on the estimate, and a MAVLink face for ground stations. It
speaks MAVLink through mavlink_io and never imports the simulator."""
