"""Pictures: genome → POV-Ray scene (scene), one POV-Ray job (job) in its sandbox (sandbox),
a generation's renders (generation) through a parallel backend (backends, batch), split into
shards (shard, slurm), what rendering did (manifest), the render settings (settings), and the
tone curve (tone)."""
