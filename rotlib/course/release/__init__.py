"""Release: ``python -m rotlib.course release`` writes the student notebooks."""
from .write import add_arguments, release_all, release_notebook  # noqa: F401
