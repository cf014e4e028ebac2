"""Procedural articulated furniture, apartments and the scene.json format."""
