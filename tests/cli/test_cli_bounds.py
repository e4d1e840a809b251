"""Sizes and counts are bounded before any work starts: every writer accepts only what every
reader accepts (exit 2 for an option out of range, nothing written)."""

from __future__ import annotations

from pathlib import Path

import pytest

from terravolve.render.settings import MAX_PICTURE_PIXELS, size_of_text
from terravolve.run.settings import init_run
from tests.helpers.cli import invoke


@pytest.mark.parametrize("text", ["100000x100000", "7072x7072", "99999999999999999999x10", "３２０x２４０",
                                  "320x", "0x240", "40000x10"])
def test_a_size_no_render_makes_is_no_size(text: str) -> None:
    assert size_of_text(text) is None


def test_sizes_up_to_the_limit_are_sizes() -> None:
    assert size_of_text("7680x4320") == (7680, 4320)
    assert size_of_text("1X1") == (1, 1)
    assert 7680 * 4320 <= MAX_PICTURE_PIXELS < 7072 * 7072


@pytest.mark.parametrize("args", [
    ["export", "g0000-00", "--size", "100000x100000"],
    ["export", "g0000-00", "--flyover", "1", "--fps", "1e-9"],
    ["evolve", "-n", str(10**12)],
    ["render", "--size", "３２０x２４０"],
    ["rank", "--measure", "9" * 400 + "*gcf+kolmogorov"],
])
def test_out_of_range_options_are_refused_before_any_work(tmp_path: Path, args: list[str]) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 2, 1)
    before = sorted(p.relative_to(layout.root) for p in layout.root.rglob("*"))
    result = invoke(*args, "--root", str(layout.root))
    assert result.exit_code == 2, result.output
    assert sorted(p.relative_to(layout.root) for p in layout.root.rglob("*")) == before


def test_init_refuses_a_seed_later_commands_would_refuse(tmp_path: Path) -> None:
    result = invoke("init", "--root", str(tmp_path / "run"), "--seed", str(2**200))
    assert result.exit_code == 2, result.output
    assert not (tmp_path / "run").exists()
