"""The battery of issue 27: each run file in turn replaced by a FIFO, a folder, a link out of the
run, random bytes, a deep-nested and a huge-integer document, and every command that reads it
run on it (in this process, under an alarm): no hang, no traceback, no re-render of a ranked
generation, nothing changed but what the command writes, nothing outside the run touched.

The run is rendered once (4 genomes at 32x24, two generations, the first ranked and bred from),
so the commands find their pictures up to date and render nothing.
"""

from __future__ import annotations

import fnmatch
import os
import random
import shutil
import signal
import stat
from collections.abc import Iterator
from pathlib import Path
from types import FrameType

import pytest
from click.testing import CliRunner

from terravolve.cli import cli
from terravolve.core.paths import Layout

pytestmark = [pytest.mark.povray, pytest.mark.slow]

#: Seconds a command may take on a tiny run before it counts as hung.
HANG = 120

KINDS = ("fifo", "folder", "link out of the run", "random bytes", "deep-nested", "huge integer")

#: Each run file (relative to the run), and the commands that read it.
FILES: dict[str, tuple[tuple[str, ...], ...]] = {
    "genomes/run.toml": (("render", "0"), ("render", "1"), ("breed", "1"), ("history",), ("score", "1")),
    "renders/autopilot.toml": (("history",), ("report",), ("evolve", "-n", "1", "--measure", "gcf", "-q")),
    "genomes/locks.toml": (("lock",), ("breed", "1")),
    "renders/gen-0000/ranking.txt": (("rank", "0"), ("history",), ("report",)),
    "renders/gen-0000/ranking.tsv": (("rank", "0"), ("history",), ("report",), ("render", "0")),
    "renders/gen-0001/scores.tsv": (("rank", "1"), ("history",), ("report",), ("score", "1")),
    "renders/gen-0000/renders.tsv": (("render", "0"), ("history",), ("report",)),
    "renders/taste.json": (("rank", "1", "--measure", "taste"), ("score", "1", "--measure", "taste")),
    "renders/gen-0001/.work/scores-cache.json": (("score", "1"), ("report",)),
    "genomes/gen-0001/g0001-01.xml": (("show", "genomes/gen-0001/g0001-01.xml"), ("validate", "1"), ("render", "1"),
                                      ("breed", "1"), ("report",)),
    "renders/gen-0001/g0001-01.png": (("score", "1"), ("rank", "1"), ("render", "1"), ("report",)),
}

#: What each command may write (globs relative to the run); anything else must stay as it was.
WRITES: dict[str, tuple[str, ...]] = {
    "render": ("renders/gen-0001/*", "renders/gen-000[01]/renders.tsv", "renders/gen-000[01]/.work/*",
               "genomes/run.toml"),
    "score": ("renders/gen-0001/scores.tsv", "renders/gen-0001/.work/*"),
    "breed": ("genomes/gen-0002*", "renders/gen-0001/ranking.tsv"),
    "evolve": ("genomes/gen-000[2-9]*", "renders/gen-000[1-9]*", "renders/autopilot.toml", "genomes/run.toml"),
    # the picture diversity's cache (report.history) is kept with each generation's hidden files
    "report": ("renders/report*", "renders/gen-000[0-9]/.work/diversity.json"),
    "history": ("renders/gen-000[0-9]/.work/diversity.json",),
    "rank": (), "lock": (), "show": (), "validate": (),
}


@pytest.fixture(scope="module")
def rendered_run(tmp_path_factory: pytest.TempPathFactory) -> Layout:
    root = tmp_path_factory.mktemp("battery") / "run"
    runner = CliRunner()
    for args in (["init", "--profile", "experiment1", "--population", "4", "--seed", "27"],
                 ["render", "0", "--size", "32x24", "-q"], ["score", "0"], ["rank", "0", "g0000-02", "g0000-01"],
                 ["breed", "0"], ["render", "1", "-q"], ["score", "1"], ["keep", "g0000-01"], ["report"]):
        result = runner.invoke(cli, [*args, "--root", str(root)])
        assert result.exit_code == 0, (args, result.output)
    return Layout(root)


def _document(target: str, kind: str) -> bytes:
    """A deep-nested or huge-integer document in the target's own format."""
    depth, digits = 3000, "9" * 5000
    if target.endswith(".toml"):
        text = ("deep = " + "[" * depth + "]" * depth) if kind == "deep-nested" else f"seed = {digits}"
    elif target.endswith(".json"):
        text = ("[" * depth + "]" * depth) if kind == "deep-nested" else f'{{"version": {digits}}}'
    elif target.endswith(".xml"):
        text = ('<genome version="1">' + "<a>" * depth + "</a>" * depth + "</genome>" if kind == "deep-nested"
                else f'<genome version="{digits}" id="g0001-01" generation="1" profile="experiment1"/>')
    elif target.endswith(".tsv"):
        text = ("rank\tid\tdecided_by\tscore\n" + "\t" * depth + "\n" if kind == "deep-nested"
                else f"rank\tid\tdecided_by\tscore\n{digits}\tg0000-01\tuser\t{digits}\n")
    elif target.endswith(".txt"):
        text = ("#" * depth + "\n" + "g0000-01\n" * depth) if kind == "deep-nested" else f"{digits}-g0000-01\n"
    else:  # a picture: a PNG header declaring a huge picture, or deep junk
        header = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR"
        return header + ((60000).to_bytes(4, "big") * 2 if kind == "huge integer" else b"\xff" * depth)
    return (text + "\n").encode("utf-8")


def _replace(path: Path, kind: str, outside: Path, rng: random.Random) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif os.path.lexists(path):
        path.unlink()
    path.parent.mkdir(parents=True, exist_ok=True)
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "folder":
        path.mkdir()
    elif kind == "link out of the run":
        path.symlink_to(outside)
    elif kind == "random bytes":
        path.write_bytes(bytes(rng.randrange(256) for _ in range(400)))
    else:
        path.write_bytes(_document(path.name, kind))


def _snapshot(root: Path) -> dict[str, tuple[int, int, int]]:
    """Every path of the run: its type, and a file's size and modification time."""
    found = {}
    for folder, dirs, files in os.walk(root):
        for name in dirs + files:
            path = Path(folder) / name
            info = path.lstat()
            kind = stat.S_IFMT(info.st_mode)
            # a folder's own time changes with what is written in it: that is judged by its files
            found[str(path.relative_to(root))] = (kind, 0, 0) if kind == stat.S_IFDIR else (
                kind, info.st_size, info.st_mtime_ns)
    return found


class Hung(Exception):
    pass


def _alarm(signum: int, frame: FrameType | None) -> None:
    raise Hung()


def _cases() -> Iterator[tuple[str, str]]:
    for target in FILES:
        for kind in KINDS:
            yield target, kind


@pytest.mark.parametrize("target, kind", list(_cases()))
def test_a_run_file_replaced_ends_every_command_that_reads_it_on_one_line(rendered_run: Layout, tmp_path: Path,
                                                                          target: str, kind: str) -> None:
    outside = tmp_path / "outside.txt"
    outside.write_text("not the run's\n")
    work = tmp_path / "run"
    shutil.copytree(rendered_run.root, work, symlinks=True)
    _replace(work / target, kind, outside, random.Random(f"{target} {kind}"))
    ranked = {path.name: path.read_bytes() for path in Layout(work).all_pictures(0)}
    bad = []
    previous = signal.signal(signal.SIGALRM, _alarm)
    try:
        for command in FILES[target]:
            before = _snapshot(work)
            signal.alarm(HANG)
            try:
                args = ["show", str(work / command[1])] if command[0] == "show" else [*command, "--root", str(work)]
                result = CliRunner().invoke(cli, args)
            except Hung:
                bad.append(f"{' '.join(command)}: hung over {HANG} s")
                continue
            finally:
                signal.alarm(0)
            said = f"{' '.join(command)}: exit {result.exit_code}: {result.output[-300:]!r}"
            crashed = result.exception is not None and not isinstance(result.exception, SystemExit)
            if crashed or isinstance(result.exception, Hung) or "Traceback" in result.output:
                bad.append(f"{said} ({type(result.exception).__name__}: {result.exception})")
            elif result.exit_code not in (0, 1, 3, 4) and not (command[0] == "show" and result.exit_code == 2):
                # (show is given the file itself: a folder there is a usage error)
                bad.append(said)
            elif result.exit_code in (1, 3, 4) and not any(line.startswith("terravolve: ")
                                                   for line in result.output.splitlines()):
                bad.append(f"{said}: no error line")
            after = _snapshot(work)
            allowed = WRITES[command[0]]
            changed = sorted(name for name in set(before) | set(after) if before.get(name) != after.get(name)
                             and not any(fnmatch.fnmatch(name, glob) for glob in allowed))
            if changed:
                bad.append(f"{' '.join(command)} changed {changed[:5]}")
            now = {path.name: path.read_bytes() for path in Layout(work).all_pictures(0)}
            if now != ranked:
                bad.append(f"{' '.join(command)} changed a picture of the ranked generation 0")
    finally:
        signal.signal(signal.SIGALRM, previous)
    assert outside.read_text() == "not the run's\n"
    assert not bad, "\n".join(bad)
