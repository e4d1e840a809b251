"""Tests of terravolve.studio."""
