"""Adaptive active-suspension control of the half car: pure cores and ROS nodes."""
