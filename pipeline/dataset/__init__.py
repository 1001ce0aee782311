"""MCAP sessions -> LeRobot v3 dataset: feature layout, splits, validation, card, info."""
