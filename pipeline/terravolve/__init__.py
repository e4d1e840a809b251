"""Terravolve: evolve POV-Ray fractal landscapes with a genetic algorithm."""

__version__ = "0.3.0"
