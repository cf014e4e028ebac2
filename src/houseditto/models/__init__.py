"""Pure-PyTorch networks: PointNet++ ops, affordance and articulation models."""
