"""The studies behind the ``lyapunov`` claims."""
