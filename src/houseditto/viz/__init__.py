"""Visualisation helpers (offline HTML point-cloud viewer)."""
