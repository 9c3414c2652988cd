"""Execute: a submission's code run as the student wrote it, in a sandboxed kernel.

:mod:`.notebook` builds the graded notebook (the student's cells, the grader's probes);
:mod:`.run` runs it under nbval in a scratch folder through a pre-forked :mod:`.worker`;
:mod:`.sandbox` confines the kernel; :mod:`.capture` (a pytest plugin outside the kernel)
records each cell's outcome. Nothing here decides a point.
"""
