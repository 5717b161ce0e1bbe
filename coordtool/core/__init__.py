"""The paper's model, pure: kinematics, settings, commands, plant, controllers, loop, metrics."""
