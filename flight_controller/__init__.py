"""The flight controller: the paper's braking attitude loops (and, later, the EKF and MAVLink face)."""
