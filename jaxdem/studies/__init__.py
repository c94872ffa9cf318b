"""Studies built from many tests: β sweeps, failure envelopes, β × D maps and their merging,
the time–error front."""
