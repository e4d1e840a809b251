"""The genetic algorithm: rank-based selection, crossover, mutation, and breeding a generation."""
