"""Simulation: the PyBullet world, cameras and scans, the floating-ball gripper."""
