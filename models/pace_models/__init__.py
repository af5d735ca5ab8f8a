"""PaceForecaster models: instruction encoding, networks, training and export (PyTorch)."""
