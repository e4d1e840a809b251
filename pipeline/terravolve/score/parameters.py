"""The built-in measures' parameters, which their versions name: shared by the registry
(:mod:`terravolve.score.measures`) and the functions (:mod:`terravolve.score.pixels`)."""

from __future__ import annotations

import zstandard

#: Zstandard at level 1: deterministic for a given zstd version and level, and about
#: 4 ms per 1024x768 grey image where zlib takes 15 ms at level 1 and 140 at level 9
#: (the compressor of version 1). It orders pictures by complexity as zlib level 9
#: does (Spearman 0.985 over the 32 renders of docs/, 0.99 with synthetic images added).
ZSTD_LEVEL = 1
#: The zstd library's version, part of the measure's version (another library may compress differently).
ZSTD_VERSION = ".".join(map(str, zstandard.ZSTD_VERSION))
#: A pixel is an edge where its grey value differs from its right or lower
#: neighbour by at least this much (0..255).
EDGE_THRESHOLD = 12
#: The dimension landscape-preference studies find people prefer (D ≈ 1.3-1.5).
PREFERRED_DIMENSION = 1.4
#: Box sides for the count, in pixels.
BOX_SIDES = (2, 4, 8, 16, 32, 64)
