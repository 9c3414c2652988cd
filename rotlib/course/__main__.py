"""``python -m rotlib.course {release,grade,merge} ...``: the teacher's commands."""
import argparse
import importlib
import sys

# command -> (module, one-line help); a command's module is imported only when it runs, so
# `release` does not pay for the grader's imports (pytest, nbval, jupyter_client).
COMMANDS = {
    "release": (".release", "write the student notebooks exercises/release/NAME.ipynb"),
    "grade": (".grade", "grade SUBMISSIONS/<student>.ipynb against an exercise set"),
    "merge": (".grade.merge", "combine the output folders of sharded grade runs into one"),
}


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(prog="python -m rotlib.course", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    chosen = argv[0] if argv and argv[0] in COMMANDS else None
    for name, (module, help_text) in COMMANDS.items():
        command = sub.add_parser(name, help=help_text, description=help_text)
        if name == chosen:
            importlib.import_module(module, __package__).add_arguments(command)
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
