"""Tests of the whole project: the wheel and sdist, the Makefile, and every command against
crafted, replaced and unwritable files."""
