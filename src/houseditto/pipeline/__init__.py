"""The interactive system: affordance maps, hotspots, interaction, refinement, aggregation."""
