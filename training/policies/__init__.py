"""Policies: each in its own folder with LeRobot's configuration / modeling / processor split."""
