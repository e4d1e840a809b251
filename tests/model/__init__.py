"""Tests of terravolve.model."""
