"""A one-line hint under a NameError in a notebook: the usual cause is cells run out of order.

A student who runs a CHECK cell before its ANSWER cell, or any cell after a kernel restart,
gets ``NameError: name 'angles_up' is not defined``. Inside IPython, importing
``rotlib.course.checks`` (the setup cell does) installs a handler that shows the usual
traceback followed by::

    Hint: `angles_up` is not defined: run the cells above first, from the setup cell down
    (Run > Run All Above).

Outside IPython nothing is installed. A kernel restarted without running the setup cell again
has no handler yet: there the plain traceback is all Python can give.
"""
import re


def hint(exc):
    """The hint line for the NameError ``exc``."""
    match = re.search(r"name '(\w+)' is not defined", str(exc))
    what = f"`{match.group(1)}` is" if match else "A name is"
    return (f"Hint: {what} not defined: run the cells above first, from the setup cell down "
            "(Run > Run All Above).")


def _show_with_hint(shell, etype, value, tb, tb_offset=None):
    """IPython custom exception handler: the usual traceback, then the hint."""
    shell.showtraceback((etype, value, tb), tb_offset=tb_offset)
    print(hint(value))


def install():
    """Install the NameError hint in the running IPython shell, if any (idempotent); return
    whether it is installed."""
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    shell = get_ipython()
    if shell is None:
        return False
    if shell.custom_exceptions not in ((), (NameError,)):  # someone else's handler: keep it
        return False
    shell.set_custom_exc((NameError,), _show_with_hint)
    return True
