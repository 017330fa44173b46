"""The bake graph: pass declarations, config, planning, caching and running."""
