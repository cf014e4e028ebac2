"""Writers of the discovered scene: URDF."""
