"""skinbake: bake the precomputed assets of a real-time human skin shader.

Library code (profiles, LUTs, blurs, curvature, normals, thickness, mesh repair)
takes arrays and returns arrays; file access, config and process exit live in
:mod:`skinbake.io`, :mod:`skinbake.pipeline` and :mod:`skinbake.cli`.
"""

import os as _os

__version__ = "0.1.0"

# numba's parallel kernels: prefer OpenMP, then its own work queue, TBB last
# (an installed-but-old TBB otherwise triggers a warning on every bake).
_os.environ.setdefault("NUMBA_THREADING_LAYER_PRIORITY", "omp workqueue tbb")
