"""How fast breeding is, and how the wheel and mutation behave over many draws (prints figures)."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from terravolve.ga.breed import BreedSettings, breed_genomes
from terravolve.ga.mutation import mutate
from terravolve.ga.selection import select_indices, selection_probabilities
from terravolve.model.genome import random_genomes
from terravolve.model.profile import load_profile
from terravolve.rank.ranking import effective_ranking
from terravolve.run.breeding import breed, resolve_breed_settings
from terravolve.run.settings import init_run


def main() -> None:
    profile = load_profile("experiment1")
    for population in (16, 256, 4096):
        ranked = random_genomes(profile, 0, population, seed=1)
        start = time.perf_counter()
        breed_genomes(ranked, 1, BreedSettings(seed=2, elite=1))
        print(f"breed_genomes, population {population:>5}: {time.perf_counter() - start:8.4f} s")
    with tempfile.TemporaryDirectory() as folder:
        layout, _, _ = init_run(Path(folder), "experiment1", 16, 3)
        start = time.perf_counter()
        breed(layout, 0, effective_ranking(layout, 0), resolve_breed_settings(layout, 0, seed=4))
        print(f"breed with files, population 16: {time.perf_counter() - start:8.4f} s")
    n, draws = 16, 100_000
    chosen = select_indices(n, draws, np.random.default_rng(5))
    observed = np.bincount(chosen[:, 0], minlength=n) / draws
    expected = selection_probabilities(n)
    print(f"wheel, {draws} spins: largest |observed - expected| {np.abs(observed - expected).max():.5f}; "
          f"top-3 share observed {observed[:3].sum():.4f}, expected {expected[:3].sum():.4f}")
    rng = np.random.default_rng(6)
    flips = [len(mutate(np.zeros(20, dtype=np.uint8), rng)[1]) for _ in range(20_000)]
    print(f"default mutation: {np.mean(flips):.4f} flipped bits per child (setting: 1), "
          f"{np.mean(np.array(flips) == 0):.4f} children unchanged")


if __name__ == "__main__":
    main()
