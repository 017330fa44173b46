"""Child process of :func:`skinbake.io.meshes.unwrap_xatlas`: one ``xatlas.parametrize`` call, arrays by file.

xatlas (C++) dereferences a null pointer on some meshes (icospheres of 82 k
faces and more, 2026-12; a closed, manifold, well-shaped mesh) and takes the
process down with SIGSEGV. Run here, such a crash ends this process only,
and the bake reports it as an input error naming the mesh.

Usage: ``python -m skinbake.io.xatlas_worker IN.npz OUT.npz``; ``IN`` holds
``positions`` (V, 3) float32 and ``faces`` (F, 3) uint32, ``OUT`` gets
``vmapping``, ``faces`` and ``uv`` as xatlas returns them.
"""

from __future__ import annotations

import sys

import numpy as np


def main(argv: list[str]) -> int:
    import xatlas

    src, dst = argv
    with np.load(src) as data:
        positions, faces = data["positions"], data["faces"]
    vmapping, new_faces, uv = xatlas.parametrize(positions, faces)
    with open(dst, "wb") as fh:
        np.savez(fh, vmapping=vmapping, faces=new_faces, uv=uv)
    return 0


if __name__ == "__main__":  # pragma: no cover - run as a child process
    sys.exit(main(sys.argv[1:]))
