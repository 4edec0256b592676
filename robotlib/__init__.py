"""The controller layer: robot descriptions, kinematics, inverse models, controllers, backends,
the side experiments (fuzzy imitation, MSI) and the `robotlib` command."""
