"""Physical constants the project uses by default (ship files and tables may carry their own rho and g)."""

RHO_SEA = 1025.0   # [kg/m^3] sea water
G_STD = 9.81       # [m/s^2] gravity

#: the rigid-body modes of the frequency- and time-domain models, in the order of every 5-vector and 5x5 matrix
#: (surge is not modelled: strip theory gives no surge radiation or excitation)
MODES = ("sway", "heave", "roll", "pitch", "yaw")
