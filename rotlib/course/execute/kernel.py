"""The student's kernel's first steps: ``python -m rotlib.course.execute.kernel SETTINGS -f FILE``.

Runs inside the sandbox of :mod:`.isolation`, before ipykernel and before any student code:
drops to the kernel's uid if one is given, makes its folders (``HOME``, ``TMPDIR``, ...: the
environment says where), sets the hard limits of :func:`.sandbox.kernel_limits`, caps what a
cell may print, keeps ipykernel's own output streams for the probe guard, then runs ipykernel
in this same process. What fails before ipykernel runs is printed on stderr, which the grader
reads (a few KB) to say why the kernel did not start.
"""
import importlib
import json
import os
import sys

from . import nofork, sandbox, strip

MAX_CELL_OUTPUT = 2 << 20
"""Characters of output a cell may print (beyond, dropped): a print in an endless loop would
otherwise push gigabytes through the grader's channel before the cell times out."""
FOLDERS = ("HOME", "TMPDIR", "IPYTHONDIR", "MPLCONFIGDIR", "JUPYTER_RUNTIME_DIR",
           "JUPYTER_CONFIG_DIR", "JUPYTER_DATA_DIR")


def cap_cell_output(limit=MAX_CELL_OUTPUT):
    """Make ipykernel drop what a cell prints beyond `limit` characters (with one notice)."""
    from ipykernel.iostream import OutStream
    write, state = OutStream.write, {"cell": None, "n": 0}

    def capped(stream, text):
        cell = stream.parent_header.get("msg_id")  # the header of the execute request
        if cell != state["cell"]:
            state.update(cell=cell, n=0)
        state["n"] += len(text)
        if state["n"] <= limit:
            return write(stream, text)
        if state["n"] - len(text) <= limit:
            write(stream, f"\n[output cut by the grader after {limit >> 20} MB]\n")
        return len(text)

    OutStream.write = capped


def keep_streams(app_class):
    """Keep the kernel's own ``sys.stdout``, ``sys.stderr`` and their ``write`` (as
    ``app_class.rotlib_streams``) once ipykernel has made them, so that the grader's probe
    guard can give them back even if the student's code replaced them."""
    init_io = app_class.init_io

    def init_and_keep(app):
        init_io(app)
        app_class.rotlib_streams = (sys.stdout, sys.stderr, type(sys.stdout).write)

    app_class.init_io = init_and_keep


def remove_absent(path=os.path.join(os.path.dirname(__file__), "absent.json")):
    """Replace the forbidden functions of packages the kernel needs (numpy's; listed by the
    grader's stripped copy, :data:`.strip.ABSENT`) in every module that holds them, before any
    student code: calling one raises ``ForbiddenFunctionError``, as a stripped function does.
    A private route inside numpy to the same computation is not closed; rotlib's own forbidden
    code is absent from disk."""
    try:
        with open(path, encoding="utf-8") as f:
            names = json.load(f)
    except (OSError, ValueError):
        return
    for name in names:
        module_name, _, attribute = name.rpartition(".")
        original = getattr(importlib.import_module(module_name), attribute, None)
        if original is None:
            continue
        def forbidden(*args, _raise=compile(strip.raise_source(name), name, "exec"), **kwargs):
            exec(_raise, {})   # what a stripped rotlib function does: tell, then raise

        for module in list(sys.modules.values()):
            for key, value in list(getattr(module, "__dict__", {}).items()):
                if value is original:
                    try:
                        setattr(module, key, forbidden)
                    except (AttributeError, TypeError):  # a read-only namespace
                        pass


def main(argv=None):
    """``SETTINGS`` is JSON: ``{"uid": int or null, "cpu": seconds, "nofork": bool}``; the
    rest goes to ipykernel (``-f CONNECTION_FILE``)."""
    argv = sys.argv[1:] if argv is None else argv
    settings, kernel_args = json.loads(argv[0]), argv[1:]
    if settings.get("uid") is not None:
        sandbox.drop_privileges(settings["uid"])
    sandbox.no_new_privileges()
    for name in FOLDERS:
        if os.environ.get(name):
            os.makedirs(os.environ[name], mode=0o700, exist_ok=True)
    from ipykernel import kernelapp
    sandbox.kernel_limits(settings.get("cpu", 3600))
    remove_absent()
    if settings.get("nofork"):
        nofork.load()   # before ipykernel's threads: they inherit the filter
    cap_cell_output()
    keep_streams(kernelapp.IPKernelApp)
    os.environ[strip.TOUCH_FD] = str(os.dup(2))  # the grader's pipe, before ipykernel takes fd 2
    sys.argv = ["ipykernel_launcher"] + kernel_args
    kernelapp.launch_new_instance()


if __name__ == "__main__":
    main()
