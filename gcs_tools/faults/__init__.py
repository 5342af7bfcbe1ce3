"""Fault injection for the reliability tests and `autogyro reliability`: hostile MAVLink,
a lossy UDP proxy for the HIL link."""
