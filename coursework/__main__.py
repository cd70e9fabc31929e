"""Command line: ``python -m coursework {release,grade,check,list,table} …`` (``make assignments``, ``make grade``)."""

from __future__ import annotations

import argparse
import os
import pathlib
import sys

from coursework import course, notebook


def _chapters(names):
    try:
        return notebook.resolve(names)
    except ValueError as exc:
        sys.exit(f"coursework: {exc}")


def cmd_release(args) -> int:
    from coursework import release

    chapters = _chapters(args.chapters)
    if not chapters:
        sys.exit("coursework: no chapter notebooks under book/ yet")
    try:
        paths = release.release(chapters, out=args.out, course_dir=args.course_dir, tests_dir=args.tests or None)
    except release.MarkupError as exc:
        print(f"\nSome chapters were not released; fix their exercise markup:\n{exc}", file=sys.stderr)
        return 1
    print(f"\n{len(paths)} student version(s) in {args.out}/. Hand out the .ipynb files; collect them as described in")
    print("book/instructors.md, then: make grade SUBMISSIONS=<dir>")
    return 0


def cmd_grade(args) -> int:
    from coursework import grade

    if not args.submissions:
        sys.exit("coursework: say where the submissions are: make grade SUBMISSIONS=<dir>")
    sub = pathlib.Path(args.submissions)
    if not sub.is_dir():
        sys.exit(f"coursework: no directory {sub}")
    chapters = _chapters(args.chapters)
    if not chapters:
        sys.exit("coursework: no chapter notebooks under book/ yet")
    problems = {cid: errs for cid, errs in ((c.id, notebook.read(c.path).errors) for c in chapters) if errs}
    if problems:
        sys.exit("coursework: broken exercise markup in " + ", ".join(problems) + " (python -m coursework check)")
    try:
        report = grade.grade(
            sub, chapters, course_dir=args.course_dir, timeout=args.timeout, full=args.full, jobs=args.jobs,
            roster=args.roster or None, config=args.config or None, tests_dir=args.tests or None,
        )
    except (ValueError, FileNotFoundError, grade.LibraryChanged) as exc:
        sys.exit(f"coursework: {exc}")
    print()
    print(grade.summary(report))
    d = report.reports_dir
    print(f"Reports: {d}/grades.csv, totals.csv, lms.csv, summary.md, similarity.md; feedback: {args.course_dir}/feedback/; "
          f"gradebook: {args.course_dir}/gradebook.db")
    return 0


def cmd_check(args) -> int:
    bad = 0
    for ch in _chapters(args.chapters):
        parsed = notebook.read(ch.path)
        status = "broken" if parsed.errors else "ok"
        print(f"{ch.id}: {status} ({len(parsed.exercises)} exercises, {len(parsed.graded)} graded)")
        for e in parsed.errors:
            print(f"  error: {e}")
        for w in parsed.warnings:
            print(f"  warning: {w}")
        bad += bool(parsed.errors)
    return 1 if bad else 0


def cmd_list(args) -> int:
    for ch in _chapters(args.chapters):
        parsed = notebook.read(ch.path)
        print(f"{ch.id}  {ch.path.relative_to(notebook.ROOT)}")
        for e in parsed.exercises:
            pts = f"{parsed.points(e):g} points" if e.graded else "not graded"
            print(f"  {e.number}. {e.label}  {e.name}  ({pts})")
    return 0


def cmd_table(args) -> int:
    from coursework import table

    if args.write:
        changed = table.write()
        print(f"{table.PAGE.relative_to(notebook.ROOT)}: {'updated' if changed else 'already up to date'}")
    else:
        print(table.table())
    return 0


def main(argv=None) -> int:
    os.environ.setdefault("JAX_PLATFORMS", "cpu")
    p = argparse.ArgumentParser(prog="python -m coursework", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("release", help="write student versions to assignments/<id>/ (make assignments)")
    r.add_argument("chapters", nargs="*", help="chapter ids (iii_6), numbers (III.6) or notebook paths; default all")
    r.add_argument("--out", type=pathlib.Path, default=notebook.ROOT / "assignments")
    r.add_argument("--course-dir", type=pathlib.Path, default=course.DEFAULT_COURSE_DIR)
    r.add_argument("--tests", default="", help="a folder of private tests cells, <grade id>.py (make assignments TESTS=dir)")
    r.set_defaults(func=cmd_release)

    g = sub.add_parser("grade", help="grade a directory of submissions (make grade SUBMISSIONS=dir)")
    g.add_argument("submissions", help="directory: <student>/…/*.ipynb or <student>.ipynb")
    g.add_argument("chapters", nargs="*", help="chapters to grade; default every chapter found in the submissions")
    g.add_argument("--course-dir", type=pathlib.Path, default=course.DEFAULT_COURSE_DIR)
    g.add_argument("--timeout", type=int, default=course.DEFAULT_TIMEOUT, help="time limit per cell, seconds")
    g.add_argument("--jobs", type=int, default=1, help="exercises graded at once (one process each)")
    g.add_argument("--full", action="store_true", help="run the whole submitted notebook, not only the graded cells")
    g.add_argument("--roster", default="", help="CSV: id, name, email, lms_id (every student gets a row)")
    g.add_argument("--config", default="", help="the course's YAML configuration (default COURSE_DIR/course.yml)")
    g.add_argument("--tests", default="", help="a folder of private tests cells, <grade id>.py (make grade TESTS=dir)")
    g.set_defaults(func=cmd_grade)

    c = sub.add_parser("check", help="check the exercise markup of chapters")
    c.add_argument("chapters", nargs="*")
    c.set_defaults(func=cmd_check)

    ls = sub.add_parser("list", help="list chapters and their exercises")
    ls.add_argument("chapters", nargs="*")
    ls.set_defaults(func=cmd_list)

    t = sub.add_parser("table", help="print (or --write into book/instructors.md) the exercises table")
    t.add_argument("--write", action="store_true")
    t.set_defaults(func=cmd_table)

    args = p.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
