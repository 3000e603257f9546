"""Tables of A, B, C, F and the RAOs over (omega, chi, beta0) and speed: building, saving, loading and validating."""

from hydro.tables.table import DriftTables, TableError, build_tables, load_tables, save_tables  # noqa: F401
