"""The node's documented mean-course rule in the cmd_velocity mode, written out once for the tests that rebuild
the node's runs natively (tests/test_ros2_node.py, tests/test_node_lookahead.py); ros2_node/README.md,
"cmd_velocity -> drift angle and heading" and the parameters max_turn_rate_deg_s and heading_deg: over each grid
interval the heading turns towards a heading target the shorter way at most max_step degrees, else at the
commanded yaw rate (ENU, z up: the compass heading turns the other way)."""

import math


def turn_over_interval(heading: float, target, yaw_rate: float, max_step: float, rate: float):
    """(new heading [deg], the target left (None once reached), the step [deg], the turn rate [rad/s, ENU])."""
    step = 0.0
    if target is not None:         # towards the target the shorter way, at most max_step per interval
        rest = (target - heading + 180.0) % 360.0 - 180.0
        step = max(-max_step, min(max_step, rest))
        if abs(rest) <= max_step:
            target = None
    elif yaw_rate != 0.0:
        step = -math.degrees(yaw_rate) / rate
    if step:
        heading = (heading + step) % 360.0
    return heading, target, step, -math.radians(step) * rate
