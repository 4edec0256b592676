"""Inverse models: stick figure -> robot joints (closed form, and the thesis's learned nets)."""
