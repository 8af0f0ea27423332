"""Stages: pure functions from typed inputs to typed outputs, with frozen parameter classes."""
