"""Report: what people read. Functions of result dicts only; nothing here runs code.

:func:`write_class_outputs` is what every run that ends with a whole class writes (``grade``
and ``merge``): ``grades.csv``, ``report.md`` and ``report.html``.
"""


def write_class_outputs(outdir, set_name, part_ids, results, late=False, gradebook=()):
    """Write the class's table and report in `outdir`; return the report's summary.
    With `late` (the run has a deadline), the table has the late work's columns too;
    `gradebook` is the table across the class's sets, shown in the report."""
    from .classreport import write_report
    from .table import write_csv
    results = list(results)
    write_csv(outdir / "grades.csv", part_ids, results, late)
    return write_report(outdir, set_name, part_ids, results, gradebook)
