"""The PyBullet world's models: URDFs of the robots (with coloured marker spheres), the
demonstrator and the boards, generated from robotlib's descriptions by `sim_models.generate`."""
