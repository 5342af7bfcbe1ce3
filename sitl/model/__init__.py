"""The vehicle model: a pure library (no sockets, no files, no clocks).

Data flows parameters -> packed arrays -> state derivative -> integrator.
"""
