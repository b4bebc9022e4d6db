"""The LeRobot face of MeanFuser, in LeRobot's three-file layout (``lerobot/policies/diffusion/``)."""
