"""``python -m rotlib.course {init,release,grade,merge,report,export,mark} ...``: the
teacher's commands."""
import argparse
import importlib
import sys

# command -> (module, one-line help); a command's module is imported only when it runs, so
# `release` does not pay for the grader's imports (nbclient, jupyter_client, zmq).
COMMANDS = {
    "init": (".grade.classdir", "write a commented CLASSDIR/class.toml for a new class"),
    "release": (".release", "write the student notebooks exercises/release/NAME.ipynb"),
    "grade": (".grade", "grade SUBMISSIONS/<student>.ipynb against an exercise set"),
    "merge": (".grade.merge", "combine the output folders of sharded grade runs into one"),
    "report": (".grade.classcmds", "write the table, report and feedback from the gradebook"),
    "export": (".grade.classcmds", "write the LMS files and written.csv from the gradebook"),
    "mark": (".grade.mark", "mark written answers in the browser (saved in the gradebook)"),
}
ARGUMENTS = {"init": "add_init_arguments"}
"""A command whose module's argument function is not ``add_arguments``."""


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(prog="python -m rotlib.course", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    chosen = argv[0] if argv and argv[0] in COMMANDS else None
    for name, (module, help_text) in COMMANDS.items():
        command = sub.add_parser(name, help=help_text, description=help_text)
        if name == chosen:
            loaded = importlib.import_module(module, __package__)
            getattr(loaded, ARGUMENTS.get(name, "add_arguments"))(command)
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
