"""The ship: offsets (offsets.py), the hull's wetted sections (hull.py), hydrostatics (hydrostatics.py), ship files
with the loading condition (shipfile.py), the ship that joins them (ship.py), and viscous roll damping
(roll_damping.py)."""

from hydro.ship.ship import BUILTIN_SHIPS, EquilibriumOffset, Ship, load_ship  # noqa: F401
from hydro.ship.shipfile import ShipFileError  # noqa: F401
