"""``python -m terravolve``: the terravolve command."""

from .cli import main

main()
