"""copolicy data pipeline: simulation, scripted teleoperation, recording, datasets, music."""
