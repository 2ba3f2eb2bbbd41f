"""Studies on top of the models: sweeps, dispersions, gradient-based design."""
