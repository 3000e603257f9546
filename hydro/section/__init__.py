"""The 2D section problem: contours and panels, the free-surface Green function and its special functions, the
zero-speed radiation/diffraction solver and the O(tau) lateral-drift problem of a section, one frequency at a time
(solver.py, drift_problem.py) or many frequencies at once (stacked.py)."""
