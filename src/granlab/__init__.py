"""granlab: a virtual laboratory for the LWD and DCP tests on unbound aggregate base (DEM on LAMMPS)."""

__version__ = "0.1.0"
