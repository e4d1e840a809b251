"""Tests of terravolve.cli.options: the options and completions several commands share."""

from __future__ import annotations

from terravolve.render.backends import BACKENDS


def test_cli_choices_follow_the_registries() -> None:
    from terravolve.cli.options import BACKEND_NAMES, QUALITY_NAMES
    from terravolve.render.scene import QUALITIES

    assert set(BACKEND_NAMES) == set(BACKENDS)
    assert set(QUALITY_NAMES) == set(QUALITIES)
