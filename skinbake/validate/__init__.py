"""``skinbake validate``: findings about a character folder and its bake output.

Each finding has a stable code (:mod:`skinbake.validate.codes`), a severity,
a file and a location. Checks live in topic modules (``config_checks``,
``texture_checks``, ``mesh_checks``, ``output_checks``); reporters in
:mod:`skinbake.validate.reporters` (text, glTF-Validator-style JSON, JUnit XML).
"""

from skinbake.validate.codes import CODES
from skinbake.validate.findings import Finding, Location, Report, Severity
from skinbake.validate.validator import validate_character

__all__ = ["CODES", "Finding", "Location", "Report", "Severity", "validate_character"]
