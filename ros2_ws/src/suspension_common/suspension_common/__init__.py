"""Shared ROS helpers of the adaptive-suspension stack."""
