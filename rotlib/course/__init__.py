"""Course tooling: the path an exercise set and a submission travel, one package per stage.

- :mod:`.author`   read and validate an instructor source (``exercises/source/NAME.ipynb``);
- :mod:`.release`  write the student copies (``exercises/release/``);
- :mod:`.checks`   the checkers: self-check in the student's kernel, verdicts in the grader;
- :mod:`.execute`  run a submission's code in a sandboxed kernel and record what each cell did;
- :mod:`.grade`    a class graded: discovery, saved results, parallel workers, verdicts;
- :mod:`.report`   what the teacher and the students read: grades.csv, feedback, Gradescope.

Imports run one way, down this list's stages (report never imports grade; execute never
imports grade). Needs nbformat and nbclient (see environment.txt); the numeric
core never imports this package.
"""
