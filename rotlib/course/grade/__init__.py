"""Grade: ``python -m rotlib.course grade``: a class, or one Gradescope submission."""
from .cli import add_arguments, run  # noqa: F401
