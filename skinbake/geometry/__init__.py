"""Geometry: the mesh container, curvature, thickness, seam welding, subdivision."""
