"""Starting and supervising the hydro node graph as separate processes (no ROS import: plain subprocesses)."""
