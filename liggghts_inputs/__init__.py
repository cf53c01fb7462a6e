"""LIGGGHTS deck fragments: one Jinja2 template per physical effect or output.

:mod:`coupling.dem.deck` composes a deck from the fragments a scene needs.  The
templates ship with the package (package data), so a non-editable install
finds them through :data:`TEMPLATES`.
"""

from importlib.resources import files
from pathlib import Path

#: The folder holding the ``*.j2`` fragments.
TEMPLATES = Path(str(files(__name__)))
