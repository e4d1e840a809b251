"""Tests of terravolve.ga."""
