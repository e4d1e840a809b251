"""Tests of terravolve.score."""
