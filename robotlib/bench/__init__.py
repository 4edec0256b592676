"""Benchmarks (`make bench`, `robotlib bench`): speed and accuracy, measured, never asserted."""
