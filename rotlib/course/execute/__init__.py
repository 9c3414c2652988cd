"""Execute: a submission's code run as the student wrote it, in a sandboxed kernel.

:mod:`.run` takes a graded notebook (the student's cells and the grader's probes, built by
``grade/graded.py``) and hands it to a pre-forked :mod:`.worker`, whose child runs it with nbclient
(:mod:`.client`) in a kernel that :mod:`.isolation` starts in bubblewrap (or in a declared
container, or as is for trusted notebooks) and :mod:`.kernel` limits before any student code;
:mod:`.sandbox` holds the limits, the process-tree kill and the scratch cleanup. Nothing here
decides a point; :mod:`.strip` makes the rotlib copy without a part's forbidden functions.
"""
