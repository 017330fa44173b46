"""Entry point: validate a character folder and, optionally, its bake output."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from skinbake.errors import InputError
from skinbake.validate.config_checks import check_config
from skinbake.validate.context import Validation
from skinbake.validate.findings import Report


def validate_character(character: Path, output_dir: Path | None = None, *, registry: Any = None) -> Report:
    """Run every check on ``character`` (and on ``output_dir`` when given).

    ``registry``: the passes (default: the built-in ones); it decides the
    config sections that exist and the passes a complete bake has.
    Raises :class:`InputError` when ``character`` is not a folder (validation
    cannot run); every defect of the character itself is a finding.
    """
    character = Path(character)
    if character.is_file() and character.name == "skinbake.toml":  # its config file: as bake and plan take it
        character = character.parent
    if not character.is_dir():
        what = "is a file, not a character folder (one holding skinbake.toml)" if character.exists() else \
            "not a character folder (no such directory)"
        raise InputError(f"{character}: {what}")
    if registry is None:
        from skinbake.passes import default_registry

        registry = default_registry()
    v = Validation(character, output_dir, registry)
    check_config(v)
    if v.config is not None:
        from skinbake.validate.mesh_checks import check_mesh
        from skinbake.validate.texture_checks import check_textures

        check_mesh(v)
        check_textures(v)
    if output_dir is not None:
        from skinbake.validate.output_checks import check_outputs

        check_outputs(v)
    return v.report
