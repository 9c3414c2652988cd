"""``grades.csv``: the grade table (its columns are the contract)."""
import csv
import os

from .escape import cell
from .feedback import num


def write_csv(path, ids, results):
    """``grades.csv``: student, one column per part (`ids`, in order), total, max, status."""
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        out = csv.writer(f)
        out.writerow(["student", *ids, "total", "max", "status"])
        for r in sorted(results, key=lambda r: r["student"]):
            out.writerow([cell(r["student"]),
                          *(num(r["parts"][i]["points"]) for i in ids), num(r["total"]),
                          num(r["max"]), cell(r["status"], limit=200)])
    os.replace(tmp, path)


