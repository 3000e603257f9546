"""The project's main job (`hydro demo`): the pipeline end to end, from the 2D section verification to the S-175 in
the time domain, through the FMU and the ROS 2 node. It sits above the core (hydro/) and the adapters (fmu/,
ros2_node/) and is the only place that joins them; `hydro demo` reaches it through the "hydro.commands" entry point.
"""
