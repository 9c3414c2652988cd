"""Answers right for another student's numbers: a note for the teacher, never a grade.

In a set with per-student numbers (``# VARIANT``), a value part whose answer is wrong for
the student's own numbers is judged again with every other student's numbers, and with the
public ones of the generic release. A full score there means the answer was computed for
someone else's problem: the report names both students (the student's feedback does not).
Only value parts whose problem data uses the numbers are compared; functions are the same
code for everyone.
"""
import copy

from ..author.variants import GENERIC


def _uses_params(plan):
    names = {name for name, _ in plan.params}
    return any(name in src for _, src in plan.problem_source for name in names)


def copy_notes(exercise, results):
    """``{student: [note, ...]}`` for the answers that match another student's numbers."""
    if not exercise.has_variants or exercise.secret is None:
        return {}   # without a secret everyone has the public numbers: nothing to tell apart
    students = sorted(results)
    params = {s: exercise.params(results[s].get("numbers_of") or s) for s in students}
    params[GENERIC] = exercise.params(GENERIC) if exercise.secret is not None else None
    notes = {}
    for part in exercise.parts:
        if part.plan.is_function or not _uses_params(part.plan):
            continue
        plans = {who: part.plan.for_params(p) for who, p in params.items() if p is not None}
        for s in students:
            r = results[s]
            p = r["parts"].get(part.id, {})
            emitted = r.get("emitted", {}).get(part.id)
            if (not emitted or p.get("points", 0) >= p.get("max", 0)
                    or p.get("mistake") == "forbidden"):   # right values, by a forbidden route
                continue
            match = next((who for who, plan in plans.items() if who != s
                          and plan.judge(emitted, part.hidden).score >= 1.0), None)
            if match is not None:
                whose = ("the generic copy's numbers (the self-study release)"
                         if match == GENERIC else f"{match}'s numbers")
                notes.setdefault(s, []).append(
                    f"{part.id}: the answer is right for {whose}, not for the student's own")
    return notes


def with_copy_notes(exercise, results):
    """`results` ({student: result}) with copy notes added to ``integrity`` (new dicts)."""
    notes = copy_notes(exercise, results)
    out = dict(results)
    for student, extra in notes.items():
        out[student] = copy.deepcopy(out[student])
        out[student]["integrity"] = list(out[student].get("integrity", [])) + extra
    return out
