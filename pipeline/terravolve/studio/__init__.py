"""The studio: rank, compare and breed a run's pictures in the browser (``terravolve studio``)."""
