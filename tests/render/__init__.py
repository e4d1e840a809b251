"""Tests of terravolve.render."""
