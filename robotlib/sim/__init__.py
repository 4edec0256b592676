"""Simulation jobs built on the PyBullet world through `robotlib.backends`."""
