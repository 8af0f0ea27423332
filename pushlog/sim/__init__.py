"""Simulation: the only code that imports pybullet."""
