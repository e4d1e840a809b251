"""Pictures: genome → POV-Ray scene (scene), one POV-Ray job (job), a generation's renders
(generation) through a parallel backend (backends), split into shards (shard, slurm), and
what rendering did (manifest)."""
