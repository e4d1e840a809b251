"""Helpers the test packages share: plain functions and constants (the fixtures live in the conftest.py files)."""
