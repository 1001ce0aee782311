"""Scripted teleoperation: IK end-effector interface, strike modes and the note-plan operator."""
