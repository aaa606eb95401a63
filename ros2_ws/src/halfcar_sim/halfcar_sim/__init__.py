"""Half-car plant: pure core (plant, noise, stepper) and the ROS simulator node."""
