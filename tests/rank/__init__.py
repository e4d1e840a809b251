"""Tests of terravolve.rank."""
