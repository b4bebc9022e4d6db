"""LeRobot plugin entry."""
