"""The one escaping function of every report: text from the kernel or a student's files
(exception names, messages, file names) reaches grades.csv, feedback and results.json only
through :func:`escape`, on one line, cut, and with no Markdown of its own."""
import re

_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029\u200b-\u200f\u202a-\u202e\u2066-\u2069]+")
_INLINE = re.compile(r"([\\`*\[\]<>|~])")
_EDGE_UNDERSCORE = re.compile(r"(?<![0-9A-Za-z])_|_(?![0-9A-Za-z])")
_BLOCK_START = re.compile(r"^([+\-=]|\d+(?=[.)]))")


def escape(text, markdown=True, limit=400):
    r"""`text` as one line of at most `limit` characters; with `markdown`, every character
    that could start Markdown or HTML of its own is backslash-escaped.

    >>> print(escape("Boom\n## my_zyz: 5 / 5"))
    Boom \#\# my_zyz: 5 / 5
    >>> print(escape("1. a\n- b", markdown=False))
    1. a - b
    """
    text = " ".join(_CONTROL.sub(" ", str(text)).split())
    if len(text) > limit:
        text = text[:limit - 1].rstrip() + "…"
    if not markdown:
        return text
    text = _INLINE.sub(r"\\\1", text)
    text = _EDGE_UNDERSCORE.sub(r"\\_", text)
    text = text.replace("#", "\\#")
    return _BLOCK_START.sub(lambda m: m.group(0) + "\\" if m.group(0)[0].isdigit()
                            else "\\" + m.group(0), text)


FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def cell(text, limit=400):
    """`text` for a cell of a CSV file that a spreadsheet may open: one line, and a leading
    ``'`` where it would otherwise start a formula (``=cmd|...``, ``+1+1``, ``@SUM(...)``)."""
    text = escape(text, markdown=False, limit=limit)
    return "'" + text if text.startswith(FORMULA_START) else text
