"""Tests of terravolve.run.records: the one owner of renders/gen-N/autopilot.toml."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from terravolve.core.errors import InputError
from terravolve.core.paths import Layout
from terravolve.run.records import recorded_quality, write_generation_record


def test_write_then_read_the_quality_back(tmp_path: Path) -> None:
    layout = Layout(tmp_path)
    assert recorded_quality(layout, 0) is None
    write_generation_record(layout, 0, decided_by="gcf", start=0, target=3, size="320x240", quality="final",
                            backend="loky")
    assert layout.autopilot_record(0).read_text(encoding="utf-8") == (
        "# Settings this generation was ranked and bred with.\n"
        'decided_by = "gcf"\nautopilot_start = 0\nautopilot_target = 3\nsize = "320x240"\n'
        'quality = "final"\nbackend = "loky"\n')
    assert recorded_quality(layout, 0) == "final"


def test_a_record_that_names_no_known_quality_tells_none(tmp_path: Path) -> None:
    layout = Layout(tmp_path)
    path = layout.autopilot_record(0)
    path.parent.mkdir(parents=True)
    for text in ['quality = "best"\n', "quality = [\n", "size = 1\n"]:
        path.write_text(text, encoding="utf-8")
        assert recorded_quality(layout, 0) is None
    path.unlink()
    os.mkfifo(path)
    with pytest.raises(InputError, match="is a FIFO, not a regular file"):  # refused at once, not waited on
        recorded_quality(layout, 0)
