"""Tests of terravolve.report."""
