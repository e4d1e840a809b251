"""Products made from a genome beyond a generation's pictures: a large final picture in
bands (picture), a 16-bit height map (heightmap), a fly-over video (flyover), and the
terrain's heights probed through POV-Ray (probe)."""
