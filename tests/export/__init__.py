"""Tests of terravolve.export."""
