"""A set's student copy, as a function of its source alone: solutions replaced by
placeholders, HIDDEN cells dropped, outputs and execution counts cleared, notebook and cell
metadata reduced to what the student and the grader need (``metadata.rotlib = {"set",
"role", "part"}`` on answer and check cells), cell ids kept from the source; with a class
secret, the copy of one student with their numbers.

Part of the source format: :mod:`rotlib.course.release` writes these copies to
``exercises/release/``, and :mod:`rotlib.course.grade.trust` compares that folder with them
(a stale release is refused), so neither stage imports the other for it.
"""
from . import variants
from .format import BEGIN, cell_role, load_source, release_cell_id, strip_solution
from .written import written_role

KEPT_CELL_METADATA = ("tags",)
NOTEBOOK_METADATA = {
    "kernelspec": {"display_name": "Python 3 (ipykernel)", "language": "python",
                   "name": "python3"},
    "language_info": {"name": "python"},
}
"""The release's notebook metadata; ``language_info`` is the source's own where it has one
(JupyterLab rewrites a partial one on opening, and the notebook would show as modified)."""


def _release_cell(set_name, index, cell, params_source=None, student=variants.GENERIC):
    """The student's version of one source cell, or ``None`` if it is instructor-only;
    the VARIANT cell becomes `params_source` (the student's numbers), and a student's copy
    says in its metadata whose numbers they are."""
    import nbformat
    if variants.is_variant_cell(cell):
        meta = {"rotlib": {"set": set_name, "role": "VARIANT", "student": student}} \
            if student != variants.GENERIC else {}
        new = nbformat.v4.new_code_cell(params_source, metadata=meta)
        new["id"] = release_cell_id(set_name, index, cell)
        return new
    role = cell_role(cell)
    if role and role.role == "HIDDEN":
        return None
    metadata = {k: cell.metadata[k] for k in KEPT_CELL_METADATA if k in cell.get("metadata", {})}
    if written_role(cell) and BEGIN in cell.source:   # the model answer stays with the teacher
        first, _, body = cell.source.partition("\n")
        cell = nbformat.from_dict({**cell, "source": first + "\n" + strip_solution(body)})
    if cell.cell_type == "markdown":
        new = nbformat.v4.new_markdown_cell(cell.source, metadata=metadata)
    else:
        source = strip_solution(cell.source) if role and role.role == "ANSWER" else cell.source
        if role:
            metadata["rotlib"] = {"set": set_name, "role": role.role, "part": role.part}
        new = nbformat.v4.new_code_cell(source, metadata=metadata)
    new["id"] = release_cell_id(set_name, index, cell)
    return new


def release_notebook(source_path, student=variants.GENERIC, secret=None):
    """The release notebook of one source, as text (nbformat JSON, sorted keys): the
    generic copy, or with `secret` the copy of `student` with their numbers."""
    import nbformat
    exercise = load_source(source_path)   # validates the format
    variant = variants.variant_source(exercise.notebook)
    params = variants.params_cell_source(
        variants.draw(variant, exercise.name, student, secret), student) if variant else None
    cells = [_release_cell(exercise.name, i, c, params, student if secret else variants.GENERIC)
             for i, c in enumerate(exercise.notebook.cells)]
    nb = nbformat.v4.new_notebook(cells=[c for c in cells if c is not None],
                                  metadata=_metadata(exercise.notebook))
    nb.nbformat, nb.nbformat_minor = 4, 5
    nbformat.validate(nb)
    return nbformat.writes(nb) + "\n"


def _metadata(source):
    info = source.get("metadata", {}).get("language_info")
    return {**NOTEBOOK_METADATA, **({"language_info": dict(info)} if info else {})}
