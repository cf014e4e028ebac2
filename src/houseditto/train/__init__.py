"""Training loops (CPU first) and checkpoints."""
