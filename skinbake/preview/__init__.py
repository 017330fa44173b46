"""Preview render of a bake: the skin model with the baked assets beside plain Lambert, on the CPU.

| module | what |
| --- | --- |
| :mod:`.camera` | perspective look-at camera and framing |
| :mod:`.raster` | z-buffered, perspective-correct triangle rasteriser (numba) |
| :mod:`.assets` | gathers mesh, textures and baked outputs from a bake folder |
| :mod:`.render` | deferred shading with :mod:`skinbake.shading`, tone mapping, the side-by-side image |
| :mod:`.synthetic` | a small synthetic bake folder (sphere) for tests and trying the tools |
"""
