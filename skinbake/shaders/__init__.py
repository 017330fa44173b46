"""Reference skin shaders (GLSL and HLSL) and the generator of their constants.

``skin.glsl`` / ``skin.hlsl`` implement :mod:`skinbake.shading`'s model;
:func:`generate.write_shader_files` writes them with the constants generated
from a bake's manifest into ``<out>/shaders/``.
"""

from skinbake.shaders.generate import generate_constants, shader_constants, write_shader_files

__all__ = ["generate_constants", "shader_constants", "write_shader_files"]
