# How to get a module that a registered implementation (an executor, a solver, ...) or the
# class a `module:Class` spec names imports but this Python lacks: the hint of the one-line
# error (heron/registry.py). Keyed by top-level module; one not listed here gets the
# entry's extra (pip install 'heron-hrc[EXTRA]') or a general hint.
modules:
  rclpy: >-
    it comes with ROS 2, not from pip: source your ROS 2 install first
    (source /opt/ros/<distro>/setup.bash) and start heron from that shell
  heron_interfaces: >-
    build examples/ros2_bridge/heron_interfaces in a ROS 2 workspace (colcon build),
    then source its install/setup.bash
  ai2thor: "pip install 'heron-hrc[ai2thor]'"
  ray: "pip install 'heron-hrc[ray]'"
  httpx: "pip install 'heron-hrc[llm]'"
  fastapi: "pip install 'heron-hrc[web]'"
  uvicorn: "pip install 'heron-hrc[web]'"
