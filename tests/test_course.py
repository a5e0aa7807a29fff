"""The course, graded with nbgrader as a lab would: release every notebook, then autograde three
students: the instructor's solved notebook (full marks), the untouched release (zero on every
exercise, every other cell still runs), and one typical wrong answer per exercise (zero on it, and
the checker's message names the slip)."""

import json
import shutil
from pathlib import Path

import pytest

pytest.importorskip("nbgrader")

from gprpend import course, exercises  # noqa: E402

pytestmark = [pytest.mark.course, pytest.mark.slow]

NOTEBOOKS = sorted(p.stem for p in course.NOTEBOOKS.glob("[0-9][0-9]_*.ipynb"))


def _cells(path):
    return json.loads(Path(path).read_text())


def _with_wrong_answers(release_nb: Path, out: Path) -> None:
    nb = _cells(release_nb)
    for cell in nb["cells"]:
        grade_id = cell.get("metadata", {}).get("nbgrader", {}).get("grade_id", "")
        if grade_id.endswith("-answer"):
            slip = exercises.get(grade_id[: -len("-answer")]).slip_code
            cell["source"] = "".join(cell["source"]) + "\n" + slip
        elif cell["cell_type"] == "markdown" and cell.get("metadata", {}).get("nbgrader", {}).get("grade"):
            cell["source"] = "Because it does."  # a written answer that only the instructor can grade
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(nb))


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    root = tmp_path_factory.mktemp("course")
    release = course.release(root)
    for name in NOTEBOOKS:
        notebook = f"{name}.ipynb"
        for student, make in (("solved", lambda out: shutil.copy2(root / "source" / name / notebook, out)),
                              ("blank", lambda out: shutil.copy2(release / name / notebook, out)),
                              ("wrong", lambda out: _with_wrong_answers(release / name / notebook, out))):
            out = root / "submitted" / student / name / notebook
            out.parent.mkdir(parents=True, exist_ok=True)
            make(out)
    env = {**__import__("os").environ, exercises.base.SOLUTIONS_ENV: "1", "GPRPEND_FAST": "1",
           "OPENBLAS_NUM_THREADS": "1"}
    table = course.grade(root, env=env)
    return root, {(r["student"], r["exercise"]): (r["points"], r["out of"]) for r in table.records()}, table


def test_every_notebook_has_its_exercises_in_place():
    problems = [p for name in NOTEBOOKS for p in course.notebook_problems(course.NOTEBOOKS / f"{name}.ipynb")]
    assert not problems, "\n".join(problems)
    assert exercises.all_exercises(), "no exercises registered"


def test_the_release_holds_no_solution():
    for name in NOTEBOOKS:
        text = (course.NOTEBOOKS / f"{name}.ipynb").read_text()
        for ex in exercises.all_exercises(name):
            assert f"exercises.solution({ex.name!r}" in text


def test_solved_notebooks_get_full_marks(graded):
    _, points, _ = graded
    for ex in exercises.all_exercises():
        assert points["solved", ex.name] == (ex.points, ex.points), ex.name


def test_the_untouched_release_gets_zero_and_every_other_cell_runs(graded):
    root, points, _ = graded
    for ex in exercises.all_exercises():
        assert points["blank", ex.name] == (0, ex.points), ex.name
    for name in NOTEBOOKS:
        nb = _cells(root / "autograded" / "blank" / name / f"{name}.ipynb")
        errors = [(i, o.get("ename")) for i, c in enumerate(nb["cells"]) if c["cell_type"] == "code"
                  for o in c.get("outputs", []) if o.get("output_type") == "error"]
        assert not errors, f"{name}: cells fail in the student's release: {errors}"
        released = (root / "release" / name / f"{name}.ipynb").read_text()
        assert "### BEGIN SOLUTION" not in released and "exercises.solution(" not in released


def test_a_typical_wrong_answer_loses_the_points_and_names_the_slip(graded):
    root, points, _ = graded
    for ex in exercises.all_exercises():
        assert points["wrong", ex.name] == (0, ex.points), ex.name
        nb = _cells(root / "autograded" / "wrong" / ex.notebook / f"{ex.notebook}.ipynb")
        (cell,) = [c for c in nb["cells"] if c.get("metadata", {}).get("nbgrader", {}).get("grade_id") == ex.name]
        shown = " ".join("".join(o.get("data", {}).get("text/html", "")) for o in cell["outputs"])
        assert ex.slip_message in shown, f"{ex.name}: the feedback does not name the slip: {shown[:300]}"


def test_flags_name_the_solved_copies_and_never_an_honest_submission(graded):
    root, _, _ = graded
    found = course.flags(root).records()
    assert {r["student"] for r in found} == {"solved"}, found  # the source notebooks call exercises.solution
    assert {r["why"] for r in found} == {"calls a worked solution"}


def test_cells_graded_by_hand_are_marked_so_and_every_exercise_is_autograded(graded):
    _, _, table = graded
    autograded = {e.name for e in exercises.all_exercises()}
    by_hand = set()
    for row in table.records():
        if row["exercise"] in autograded:
            assert row["graded"] == "auto", row
        elif row["student"] == "wrong":  # an answer written: it waits for the instructor
            assert row["graded"] == "grade by hand" and row["points"] == 0, row
            by_hand.add(row["exercise"])
        else:  # unchanged from the release or the source: nbgrader scores it by itself
            assert row["graded"] == "auto", row
    assert by_hand, "no cell graded by hand was found (notebook 02 has one)"
