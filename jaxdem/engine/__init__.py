"""The engine: static configuration, traced parameters and state, the step, the records, scene
building and the jitted time loop (serial and batched)."""
