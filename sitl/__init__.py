"""autogyro-sitl: software-in-the-loop simulator of a tethered quad-rotor autogyro."""

__version__ = "0.1.0"
