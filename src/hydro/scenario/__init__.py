"""In-process scenario runner: plant and controllers stepped in simulated time."""
