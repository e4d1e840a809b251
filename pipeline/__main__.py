"""``python -m pipeline``: the evoscape command."""

from .cli import main

main()
