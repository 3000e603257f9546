"""`hydro fmu build`: parsing only; the build is fmu.build.build_fmu (fmu/README.md)."""

from __future__ import annotations


def _cmd_fmu_build(args, out=None):
    from fmu.build import cli_build

    return cli_build(args, out)


def register(subparsers) -> None:
    """Add the `fmu` sub-command (with `fmu build`) to the hydro CLI's sub-parsers."""
    fm = subparsers.add_parser("fmu", help="FMI 2.0 co-simulation FMU of the time-domain model (fmu/README.md)")
    fm_sub = fm.add_subparsers(dest="fmu_command", metavar="FMU_COMMAND", required=True)
    fb = fm_sub.add_parser("build", help="build ShipMotions.fmu from a table file",
                           description="Build the ShipMotions FMU (FMI 2.0 co-simulation, pythonfmu) with the table "
                                       "in its resources; see fmu/README.md for its variables.")
    fb.add_argument("--tables", required=True, help="table file from hydro tables (or hydro demo)")
    fb.add_argument("--out", default="ShipMotions.fmu", help="FMU file to write (default ShipMotions.fmu)")
    fb.set_defaults(func=_cmd_fmu_build)
