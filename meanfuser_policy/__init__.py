"""MeanFuser one-step multi-modal driving planner for LeRobot and TorchRL, with its highway-env world.

Subpackages: ``envs`` (plan-tracking world), ``experts`` (demonstrator, reference planner),
``data`` (LeRobotDataset recorder).
"""

__version__ = "0.1.0"
