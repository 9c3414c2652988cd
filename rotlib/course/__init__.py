"""Course tooling: releasing exercise sets to students and grading their submissions.

Needs nbformat, nbclient, nbval and pytest (see environment.txt); the numeric core never
imports this package.
"""
