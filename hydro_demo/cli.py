"""`hydro demo`: parsing only; the job is hydro_demo.main_job.main_job."""

from __future__ import annotations

import sys


def _cmd_demo(args, out=None):
    from hydro_demo.main_job import main_job

    main_job(args.out, panels=args.panels, roll_damping=args.roll_damping, stream=out or sys.stdout)
    return 0


def register(subparsers) -> None:
    """Add the `demo` sub-command to the hydro CLI's sub-parsers."""
    from hydro_demo.main_job import main_job

    d = subparsers.add_parser("demo", help="the main job: verification, S-175 RAOs, tables, figures, time domain, "
                                           "FMU and ROS 2 node runs", description=main_job.__doc__)
    d.add_argument("--out", default="out", help="output directory (default ./out)")
    d.add_argument("--panels", type=int, default=40, help="panels on the semicircle (default 40)")
    d.add_argument("--roll-damping", choices=["ikeda", "critical", "none"], default="ikeda",
                   help="viscous roll damping model of the S-175 RAOs (default ikeda)")
    d.set_defaults(func=_cmd_demo)
