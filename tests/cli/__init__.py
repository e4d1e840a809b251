"""Tests of terravolve.cli."""
