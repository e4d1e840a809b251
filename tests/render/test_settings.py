"""Tests of terravolve.render.settings: one set of render settings, and its defaults."""

from __future__ import annotations

import dataclasses

import pytest

from terravolve.render.backends import BACKENDS, BackendOptions
from terravolve.render.scene import PRESETS
from terravolve.render.settings import (
    DEFAULT_BACKEND,
    DEFAULT_QUALITY,
    DEFAULT_RETRIES,
    DEFAULT_SIZE,
    RenderSettings,
    format_size,
)


def test_defaults_are_the_papers_size_draft_quality_on_this_machine() -> None:
    settings = RenderSettings()
    assert settings.size == DEFAULT_SIZE == (320, 240)
    assert settings.quality == DEFAULT_QUALITY == "draft"
    assert settings.backend == DEFAULT_BACKEND == "loky"
    assert settings.jobs is None and settings.timeout is None
    assert settings.options == BackendOptions() and settings.options.scheduler is None
    assert settings.retries == DEFAULT_RETRIES == 1


def test_the_defaults_name_a_known_quality_and_backend() -> None:
    assert DEFAULT_QUALITY in PRESETS and DEFAULT_BACKEND in BACKENDS


def test_settings_are_frozen_and_compare_by_value() -> None:
    settings = RenderSettings((48, 36), "final", jobs=2, timeout=5.0)
    assert settings == RenderSettings((48, 36), "final", 2, 5.0)
    assert settings != RenderSettings((48, 36), "final", 2, 6.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        settings.size = (1, 1)  # type: ignore[misc]
    assert dataclasses.replace(settings, backend="serial").backend == "serial"


def test_format_size() -> None:
    assert format_size((320, 240)) == "320x240"
    assert format_size(DEFAULT_SIZE) == "320x240" and format_size((48, 36)) == "48x36"


def test_an_export_s_default_time_limit_grows_with_its_size_and_quality() -> None:
    from terravolve.render.settings import EXPORT_TIMEOUT_MIN, default_export_timeout

    assert default_export_timeout((64, 48), "final") == EXPORT_TIMEOUT_MIN
    hd_draft, hd_final = default_export_timeout((1920, 1080), "draft"), default_export_timeout((1920, 1080), "final")
    assert EXPORT_TIMEOUT_MIN < hd_draft < hd_final == round(1920 * 1080 / 1e6 * 6000)
    assert default_export_timeout((7680, 4320), "final") > 4 * hd_final
