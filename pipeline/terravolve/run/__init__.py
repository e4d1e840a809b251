"""A run, as files: its settings and first generation (settings), a new run branched from
chosen genomes (branch), and breeding, rendering and scoring a generation after another,
by a person's ranking or the autopilot's measure (autopilot)."""
