"""Strip theory and motions: forward-speed strip theory at zero drift, the rigid-body motion equations, the
drift-extended (O(tau)) strip theory, and the seakeeping workflow that joins them to a ship."""
