"""Exploration-driven data collection and the on-disk datasets."""
