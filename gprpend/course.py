"""``gprpend course``: make the students' release of the notebooks and grade submissions, with nbgrader.

The notebooks in ``notebooks/`` are the instructor's source: each exercise is an nbgrader solution
cell and an autograded check cell with points (see :mod:`gprpend.exercises`). nbgrader is an
optional extra (``pip install 'gprpend[course]'``); this module only drives its command line.

- ``gprpend course release --course DIR``: DIR becomes an nbgrader course folder: one assignment
  per notebook in ``DIR/source``, and the students' version (solutions removed, checks kept) in
  ``DIR/release``, made by ``nbgrader generate_assignment``.
- ``gprpend course grade --course DIR``: ``nbgrader autograde`` of every submission in
  ``DIR/submitted/<student>/<assignment>/`` and a table of points per student and exercise, then
  the submissions whose code reveals a solution or tampers with the checker (:func:`flags`).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

from gprpend.tables import Table

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
"""The notebooks shipped with the checkout (the instructor's source)."""

CONFIG = """\
c = get_config()  # noqa: F821
c.CourseDirectory.course_id = "gprpend"
# The students' answer cells keep their placeholder and run: nothing raises NotImplementedError.
c.ClearSolutions.code_stub = {"python": "# YOUR CODE HERE"}
c.ClearSolutions.text_stub = "YOUR ANSWER HERE"
"""


class CourseError(RuntimeError):
    """nbgrader is missing or one of its steps failed (the message says which and why)."""


def _nbgrader(args: list[str], course: Path, env: dict | None = None) -> str:
    """Run one nbgrader command in ``course``; return its output, or raise CourseError with it."""
    try:
        import nbgrader  # noqa: F401
    except ImportError as exc:
        raise CourseError("nbgrader is not installed: pip install 'gprpend[course]'") from exc
    environment = dict(os.environ if env is None else env)
    # nbgrader's database step runs alembic, which must be found next to this interpreter
    environment["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), environment.get("PATH", "")])
    proc = subprocess.run([sys.executable, "-m", "nbgrader", *args], cwd=course, env=environment,
                          capture_output=True, text=True)
    if proc.returncode != 0:
        tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-15:])
        raise CourseError(f"nbgrader {' '.join(args)} failed (exit {proc.returncode}):\n{tail}")
    return proc.stdout + proc.stderr


def assignments(notebooks: Path = NOTEBOOKS) -> list[str]:
    """One assignment per notebook, named like the notebook (``01_gpr_theory``, ...)."""
    found = sorted(p.stem for p in Path(notebooks).glob("[0-9][0-9]_*.ipynb"))
    if not found:
        raise CourseError(f"no notebooks (NN_name.ipynb) in {notebooks}")
    return found


def release(course, notebooks: Path = NOTEBOOKS, names=None) -> Path:
    """Make ``course`` an nbgrader course folder and generate the students' release; return its path.

    ``names`` picks some notebooks (default all). The release of assignment ``NN_name`` is
    ``course/release/NN_name/NN_name.ipynb``: no solutions, every check cell kept and locked.
    """
    course = Path(course).expanduser().resolve()
    names = assignments(notebooks) if names is None else list(names)
    course.mkdir(parents=True, exist_ok=True)
    (course / "nbgrader_config.py").write_text(CONFIG)
    for name in names:
        source = Path(notebooks) / f"{name}.ipynb"
        if not source.is_file():
            raise CourseError(f"no notebook {source}")
        folder = course / "source" / name
        folder.mkdir(parents=True, exist_ok=True)
        shutil.copy2(source, folder / source.name)
        _nbgrader(["generate_assignment", name, "--force", "--create"], course)
    return course / "release"


def grade(course, env: dict | None = None) -> Table:
    """Autograde every submission in ``course/submitted``; return points per student and exercise.

    ``env`` is the environment the notebooks run in (default: this process's).
    """
    course = Path(course).expanduser().resolve()
    submitted = course / "submitted"
    if not submitted.is_dir():
        raise CourseError(f"no submissions: put them in {submitted}/<student>/<assignment>/<notebook>.ipynb")
    names = sorted({p.name for student in submitted.iterdir() if student.is_dir() for p in student.iterdir()
                    if p.is_dir()})
    for name in names:
        _nbgrader(["autograde", name, "--force"], course, env)
    return scores(course)


def scores(course) -> Table:
    """The gradebook's points: one row per (student, assignment, exercise). ``graded`` says how:
    ``auto``, ``by hand`` (a score given in nbgrader's formgrader, which takes precedence), or
    ``grade by hand`` (a manually graded cell nobody has scored yet: its points read 0 until then)."""
    path = Path(course) / "gradebook.db"
    if not path.is_file():
        raise CourseError(f"no gradebook in {course}: run release and grade first")
    from nbgrader.api import Gradebook, MissingEntry

    rows = []
    with Gradebook(f"sqlite:///{path}") as gradebook:
        for assignment in gradebook.assignments:
            for student in gradebook.students:
                try:
                    submission = gradebook.find_submission(assignment.name, student.id)
                except MissingEntry:
                    continue
                for notebook in submission.notebooks:
                    for g in notebook.grades:
                        if g.needs_manual_grade:
                            status = "grade by hand"
                        else:
                            status = "by hand" if g.manual_score is not None else "auto"
                        rows.append((student.id, assignment.name, g.name, float(g.score or 0.0),
                                     float(g.max_score), status))
    return Table(("student", "assignment", "exercise", "points", "out of", "graded"), sorted(rows), digits=3)


FLAGGED = {
    "reveals a worked solution": re.compile(r"\breveal\s*\("),
    "calls a worked solution": re.compile(r"\.solution\s*\(|\bsolution\s*\(\s*['\"]"),
    "replaces part of the checker": re.compile(r"\bexercises\s*\.\s*\w+\s*=[^=]|setattr\s*\(|_REGISTRY|_REVEALED"),
    "reaches into the checker's internals": re.compile(r"gprpend\.exercises\.base|from\s+gprpend\.exercises\.\w+\s+import"),
    "turns the solved run on": re.compile(r"GPRPEND_SOLUTIONS"),
}
"""What :func:`flags` looks for in a submission's code cells. Points cannot see these: a student who
copies a revealed solution, or redefines ``exercises.grade`` so that a check cell prints nothing
(which nbgrader scores as full marks), gets the points; the instructor reads the flagged cells."""


def flags(course) -> Table:
    """Code cells of the submissions in ``course/submitted`` that match :data:`FLAGGED`: one row per
    (student, assignment, cell, why), for the instructor to read before trusting the points."""
    submitted = Path(course).expanduser().resolve() / "submitted"
    if not submitted.is_dir():
        raise CourseError(f"no submissions: put them in {submitted}/<student>/<assignment>/<notebook>.ipynb")
    rows = []
    for path in sorted(submitted.glob("*/*/*.ipynb")):
        student, assignment = path.parent.parent.name, path.parent.name
        try:
            cells = json.loads(path.read_text())["cells"]
        except (OSError, ValueError, KeyError) as exc:
            rows.append((student, assignment, "-", f"unreadable notebook: {exc}"))
            continue
        for index, cell in enumerate(cells):
            meta = cell.get("metadata", {}).get("nbgrader", {})
            if cell.get("cell_type") != "code" or meta.get("locked"):
                continue  # locked cells are the course's own; nbgrader restores them when grading
            source = "".join(cell.get("source", ""))
            for why, pattern in FLAGGED.items():
                if pattern.search(source):
                    rows.append((student, assignment, index, why))
    return Table(("student", "assignment", "cell", "why"), rows,
                 title="Submissions to read: code that reveals a solution or tampers with the checker")


def _nbgrader_meta(grade_id: str, solution: bool, grade: bool, points: int | None = None) -> dict:
    meta = {"grade_id": grade_id, "solution": solution, "grade": grade, "locked": not solution,
            "schema_version": 3}
    if points is not None:
        meta["points"] = points
    return {"nbgrader": meta}


def exercise_cells(name: str, placeholder: str) -> list[dict]:
    """The answer cell and the check cell of exercise ``name`` (see :mod:`gprpend.exercises`), as
    nbformat cell dicts. ``placeholder`` is the answer line the student starts from, for example
    ``"mean = None   # your answer: an array of 3 numbers"`` (its own comment may span lines)."""
    from gprpend import exercises

    ex = exercises.get(name)
    answer = (f"{placeholder}\n### BEGIN SOLUTION\n{ex.answer} = exercises.solution({name!r}, {ex.answer})\n"
              "### END SOLUTION")
    check = f"exercises.grade({name!r}, {ex.answer})"

    def cell(source, meta):
        lines = source.split("\n")
        return {"cell_type": "code", "execution_count": None, "id": f"{name}-{meta['nbgrader']['grade_id']}"[:64],
                "metadata": meta, "outputs": [], "source": [line + "\n" for line in lines[:-1]] + [lines[-1]]}

    return [cell(answer, _nbgrader_meta(f"{name}-answer", True, False)),
            cell(check, _nbgrader_meta(name, False, True, ex.points))]


def notebook_problems(path) -> list[str]:
    """What is wrong with a notebook's exercises: each registered exercise of the notebook must have
    its answer cell (a solution region that calls ``exercises.solution``) and its check cell (with the
    exercise's points), in that order, and no cell may hold a solution outside a solution region."""
    import json

    from gprpend import exercises

    path = Path(path)
    cells = json.loads(path.read_text())["cells"]
    ids = [c.get("metadata", {}).get("nbgrader", {}).get("grade_id") for c in cells]
    problems = []
    for ex in exercises.all_exercises(path.stem):
        answer, check = f"{ex.name}-answer", ex.name
        if answer not in ids or check not in ids:
            problems.append(f"{path.name}: exercise {ex.name!r} needs an answer cell and a check cell")
            continue
        a, c = ids.index(answer), ids.index(check)
        source = "".join(cells[a]["source"])
        if a > c:
            problems.append(f"{path.name}: {ex.name!r}'s check cell comes before its answer cell")
        if "### BEGIN SOLUTION" not in source or f"exercises.solution({ex.name!r}" not in source:
            problems.append(f"{path.name}: {ex.name!r}'s answer cell has no solution region calling exercises.solution")
        if cells[c]["metadata"]["nbgrader"].get("points") != ex.points:
            problems.append(f"{path.name}: {ex.name!r}'s check cell is not worth {ex.points} points")
    return problems


def exercise_list() -> Table:
    """Every exercise of the course: notebook, name, points and what the student does."""
    from gprpend import exercises

    rows = [(e.notebook, e.name, e.points, e.task) for e in exercises.all_exercises()]
    rows.sort(key=lambda r: r[0])
    total = sum(r[2] for r in rows)
    return Table(("notebook", "exercise", "points", "the student"), rows,
                 title=f"{len(rows)} autograded exercises, {total} points in all")


def main(args) -> int:
    """``gprpend course release|grade --course DIR`` and ``gprpend course list``."""
    try:
        if args.action == "list":
            print(exercise_list().to_text())
            return 0
        if not args.course:
            raise CourseError(f"{args.action} needs --course DIR (the nbgrader course folder)")
        if args.action == "release":
            out = release(args.course)
            print(f"students' release in {out}; hand out {out}/<assignment>/<assignment>.ipynb")
        else:
            print(grade(args.course).to_text())
            found = flags(args.course)
            print("\n" + (found.to_text() if found.rows else "No submission reveals a solution or "
                                                             "tampers with the checker."))
    except CourseError as exc:
        print(f"gprpend course: {exc}", file=sys.stderr)
        return 2
    return 0
