"""Studies over many runs: the suite and its claims, law B, round-off, fault matrices."""
