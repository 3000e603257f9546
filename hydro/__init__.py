"""hydro: strip method for a laterally drifting ship in waves (Yasukawa, Adnan & Nishi).

The package reads as the pipeline (each layer imports only the ones above it in this list):

    section/      the 2D section problem: contours and panels, the free-surface Green function, the zero-speed
                  radiation/diffraction solver, the O(tau) lateral-drift problem
    ship/         the ship: offsets, hull sections, hydrostatics, mass, ship files, viscous roll damping
    drift.py      the drift angle beta0 and what follows from it (V0, tau, the encounter frequency)
    strip/        strip theory and motions: forward-speed strip theory, the motion equations, the drift-extended
                  (O(tau)) strip theory, the seakeeping workflow
    tables/       A, B, C, F and the RAOs over (omega, chi, beta0) and speed, saved and validated
    timedomain/   waves, the state-space radiation memory, the Cummins-equation model, the simulation API, frames
    manoeuvring/  the manoeuvring model (rudder and propeller) beside the time domain
    cli.py        the command line (parsing and calls); the FMU (fmu/) and the ROS 2 node (ros2_node/) are
                  adapters on top, and hydro never imports them

The paper's equations and the functions that implement them: docs/theory/equations.md.
"""

import os as _os

# The linear algebra here works on many small matrices, for which OpenBLAS's thread pool costs far more than it
# saves (a 19-section database: 21 s multi-threaded against 0.6 s single-threaded on the 2-core machine). Default to
# one BLAS thread unless the user has chosen otherwise; this only takes effect if numpy is not imported yet.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")

__version__ = "0.1.0"
