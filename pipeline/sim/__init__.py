"""MuJoCo chime world: configuration, MJCF generation, physics, contacts, sound, constraints."""
