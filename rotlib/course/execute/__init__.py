"""Execute: a submission's code run as the student wrote it, in a sandboxed kernel.

:mod:`.notebook` builds the graded notebook (the student's cells, the grader's probes);
:mod:`.run` runs it under nbval in a scratch folder through a pre-forked :mod:`.worker`;
:mod:`.isolation` puts the kernel in bubblewrap's namespaces as its own user where it can,
:mod:`.sandbox` sets its hard limits and Landlock rules; :mod:`.capture` (a pytest plugin
outside the kernel) starts it and records each cell's outcome. Nothing here decides a point.
"""
