"""Analyses of the model: equilibrium sweeps, calibration, validation, model figures, the benchmark.

The package sits above `sitl.model` and below nothing: it imports the model (and, for the
lockstep benchmark, `mavlink_io` and the SITL and minimal flight-controller processes, which it
starts as subprocesses), never `gcs_tools` or `flight_controller`; `gcs_tools.cli` dispatches
`autogyro bench|equilibria|calibrate|validate` to it. The paper's reference numbers are defined
once, in `analysis.paper`.
"""
