"""Child process of the mesh loader: the C++ libraries that can crash the process run here.

- ``xatlas`` (:func:`skinbake.io.meshes.unwrap_xatlas`): xatlas dereferences a null pointer on
  some meshes (icospheres of 82 k faces and more, xatlas 0.0.11, 2026-12; closed, manifold,
  well-shaped meshes) and takes the process down with SIGSEGV.
- ``pymeshlab`` (the reader of OBJ and PLY files trimesh cannot parse): pymeshlab 2025.7.post1
  segfaults reading a 4-face OBJ whose last face line ends in a comment (checked Dec 17 2026).

Run here, such a crash ends this process only, and the bake reports it as an input error naming
the mesh.

Usage::

    python -m skinbake.io.mesh_worker xatlas IN.npz OUT.npz      # IN: positions (V, 3) float32,
                                                                 # faces (F, 3) uint32
    python -m skinbake.io.mesh_worker pymeshlab MESH_FILE OUT.npz

``OUT`` gets ``vmapping``, ``faces`` and ``uv`` as xatlas returns them, or ``positions``,
``faces`` and, when the file has them, ``wedge_uv`` (F, 3, 2) or ``vertex_uv`` (V, 2).
"""

from __future__ import annotations

import sys

import numpy as np


def _xatlas(src: str, dst: str) -> None:
    import xatlas

    with np.load(src) as data:
        positions, faces = data["positions"], data["faces"]
    vmapping, new_faces, uv = xatlas.parametrize(positions, faces)
    with open(dst, "wb") as fh:
        np.savez(fh, vmapping=vmapping, faces=new_faces, uv=uv)


def _pymeshlab(mesh_file: str, dst: str) -> None:
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(mesh_file)
    m = ms.current_mesh()
    out = {"positions": np.asarray(m.vertex_matrix(), dtype=np.float64),
           "faces": np.asarray(m.face_matrix(), dtype=np.int64)}
    if m.has_wedge_tex_coord():
        out["wedge_uv"] = np.asarray(m.wedge_tex_coord_matrix(), dtype=np.float64).reshape(-1, 3, 2)
    elif m.has_vertex_tex_coord():
        out["vertex_uv"] = np.asarray(m.vertex_tex_coord_matrix(), dtype=np.float64)
    with open(dst, "wb") as fh:
        np.savez(fh, **out)


def main(argv: list[str]) -> int:
    """Run one command; a failure is one line on stderr (pymeshlab's messages span several) and
    exit status 1."""
    command, *args = argv
    try:
        {"xatlas": _xatlas, "pymeshlab": _pymeshlab}[command](*args)
    except Exception as exc:  # noqa: BLE001 - reported to the parent, which names the mesh
        print(f"{type(exc).__name__}: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":  # pragma: no cover - run as a child process
    sys.exit(main(sys.argv[1:]))
