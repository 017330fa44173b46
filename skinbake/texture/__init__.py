"""Texture-space helpers shared by the passes: UV rasterisation, padding, sampling."""
