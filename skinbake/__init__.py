"""skinbake: bake the precomputed assets of a real-time human skin shader.

Library code (profiles, LUTs, blurs, curvature, normals, thickness, mesh repair)
takes arrays and returns arrays; file access, config and process exit live in
:mod:`skinbake.io`, :mod:`skinbake.pipeline` and :mod:`skinbake.cli`.
"""

__version__ = "0.1.0"
