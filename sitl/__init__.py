"""autogyro-sitl: software-in-the-loop simulator of a tethered quad-rotor autogyro."""

from mavlink_io import __version__

__all__ = ["__version__"]
