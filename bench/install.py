"""Install-size benchmark: the base install and each extra, in fresh virtual environments.

Builds the wheel of this tree (and of ``--baseline REF``, a git commit, for the same run's
figure before), then for each wheel makes a fresh virtual environment per variant: the
base install (``pip install terravolve-*.whl``) and the base with each extra
(``pip install 'terravolve-*.whl[video]'``, ...). Prints each environment's size on disk
(site-packages and the whole venv, pip and setuptools included, as a user's venv holds
them), each extra's size over the base, and the largest packages of the base install, with
the load from ``uptime``. Dependencies come from pip's configured indexes (its cache keeps
a second run quick).

Usage: python bench/install.py [--baseline REF] [--extras video,cluster] [--top 8]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

PROJECT = Path(__file__).resolve().parent.parent
MIB = 1024 * 1024


def disk_size(path: Path) -> int:
    """Bytes on disk under ``path`` (files and links counted once, as du does)."""
    seen, total = set(), 0
    for folder, _, files in os.walk(path):
        for name in files:
            stat = os.lstat(os.path.join(folder, name))
            if (stat.st_dev, stat.st_ino) in seen:
                continue
            seen.add((stat.st_dev, stat.st_ino))
            total += stat.st_blocks * 512
    return total


def build_wheel(source: Path, out: Path) -> Path:
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                    "-w", str(out), str(source)], check=True, capture_output=True, timeout=600)
    return next(out.glob("terravolve-*.whl"))


def source_of(ref: str, work: Path) -> Path:
    """The tree of git commit ``ref``, unpacked into ``work``."""
    target = work / f"src-{ref.replace('/', '_')}"
    target.mkdir()
    archive = subprocess.run(["git", "-C", str(PROJECT), "archive", ref], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(target)], input=archive, check=True)
    return target


def install(wheel: Path, extras: str, venv: Path) -> tuple[int, int, dict[str, int]]:
    """A fresh venv with the wheel (and ``extras``): its site-packages' and whole size, and each top entry's."""
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    spec = f"{wheel}[{extras}]" if extras else str(wheel)
    done = subprocess.run([str(venv / "bin" / "pip"), "install", "-q", spec], capture_output=True, text=True,
                          timeout=1800)
    if done.returncode != 0:
        raise SystemExit(f"pip install {spec} failed: {done.stderr[-2000:]}")
    site = Path(subprocess.run([str(venv / "bin" / "python"), "-c",
                                "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    entries = {entry.name: disk_size(entry) if entry.is_dir() else entry.lstat().st_blocks * 512
               for entry in site.iterdir()}
    return disk_size(site), disk_size(venv), entries


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default=None, help="a git commit to measure in the same run (before)")
    parser.add_argument("--extras", default="video,cluster", help="extras to measure, comma-separated")
    parser.add_argument("--top", type=int, default=8, help="largest packages of the base install to list")
    args = parser.parse_args()
    extras = [e for e in args.extras.split(",") if e]
    print(f"load at the start: {subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip()}")
    with tempfile.TemporaryDirectory(prefix="terravolve-install-") as folder:
        work = Path(folder)
        trees = [("this tree", PROJECT)]
        if args.baseline:
            trees.insert(0, (f"baseline {args.baseline}", source_of(args.baseline, work)))
        for label, source in trees:
            out = work / f"wheel-{len(list(work.iterdir()))}"
            wheel = build_wheel(source, out)
            print(f"\n{label}: {wheel.name}")
            site, whole, entries = install(wheel, "", work / f"venv-{out.name}-base")
            print(f"  base install: {site / MIB:7.1f} MiB site-packages, {whole / MIB:7.1f} MiB the whole venv")
            for name, size in sorted(entries.items(), key=lambda item: -item[1])[:args.top]:
                print(f"    {name:<40} {size / MIB:7.1f} MiB")
            for extra in extras:
                extra_site, extra_whole, _ = install(wheel, extra, work / f"venv-{out.name}-{extra}")
                print(f"  [{extra}]: {extra_whole / MIB:7.1f} MiB the whole venv, "
                      f"{(extra_whole - whole) / MIB:+7.1f} MiB over the base")
    print(f"\nload at the end: {subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip()}")


if __name__ == "__main__":
    main()
