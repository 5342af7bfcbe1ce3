"""Test-only fault injection for the reliability tests: hostile MAVLink (hostile.py) and
a lossy UDP proxy for the HIL link (lossy_proxy.py, run as `python -m tests.faults.lossy_proxy`).
Nothing in the product imports these."""
