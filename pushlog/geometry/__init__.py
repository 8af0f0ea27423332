"""Geometry: SE(2) on (..., 3) pose arrays, SE(3) for transform chains."""
