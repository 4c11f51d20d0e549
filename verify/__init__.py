"""verify: certified convergence conditions of learning controllers for robots."""

__version__ = "0.1.0"
