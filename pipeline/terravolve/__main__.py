"""``python -m terravolve`` and the ``terravolve`` command.

``terravolve --version`` answers here, without loading the command line; everything else
is terravolve.cli's.
"""

from __future__ import annotations

import sys


def main() -> None:
    if sys.argv[1:] == ["--version"]:
        from terravolve import __version__

        print(f"terravolve, version {__version__}")
        return
    from terravolve.cli import main as cli_main

    cli_main()


if __name__ == "__main__":
    main()
