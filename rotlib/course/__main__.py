"""``python -m rotlib.course {release,grade} ...``: the teacher's two commands."""
import argparse
import sys


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m rotlib.course", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    from . import release, grade  # each module adds its own arguments
    release.add_arguments(sub.add_parser("release", help=release.__doc__.splitlines()[0]))
    grade.add_arguments(sub.add_parser("grade", help=grade.__doc__.splitlines()[0]))

    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
