"""Tests of terravolve.run."""
