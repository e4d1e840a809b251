"""Tests of terravolve.core."""
