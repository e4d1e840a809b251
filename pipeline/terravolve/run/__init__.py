"""A run, as files: its settings and first generation (settings), a new run branched from
chosen genomes (branch), and breeding, rendering and scoring a generation after another,
by a person's ranking or the autopilot's measure (autopilot)."""

#: Limits every writer and reader of a run's settings share (here, so the command line's
#: options can name them without importing the run's modules).
#: No run needs more genomes a generation (the paper's had 16); more would exhaust memory.
MAX_POPULATION = 10_000
#: Seeds are what numpy's SeedSequence takes: whole numbers >= 0 (the CLI's are 32-bit).
MAX_SEED = 2**128 - 1
