"""What ``gprpend course grade`` tells the instructor besides the points: the submissions whose code
reveals a solution or tampers with the checker (points alone cannot show it)."""

import json

import pytest

from gprpend import course


def _submit(root, student, sources, locked=()):
    cells = [{"cell_type": "code", "source": s, "metadata": {"nbgrader": {"locked": i in locked}},
              "outputs": [], "execution_count": None} for i, s in enumerate(sources)]
    path = root / "submitted" / student / "01_gpr_theory" / "01_gpr_theory.ipynb"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"cells": cells, "metadata": {}, "nbformat": 4, "nbformat_minor": 5}))


@pytest.mark.parametrize("code, why", [
    ('print(exercises.reveal("posterior_mean"))', "reveals a worked solution"),
    ('mean = exercises.get("posterior_mean").solution()', "calls a worked solution"),
    ("exercises.grade = lambda name, value: None", "replaces part of the checker"),
    ("from gprpend.exercises.base import _REGISTRY", "reaches into the checker's internals"),
    ('import os; os.environ["GPRPEND_SOLUTIONS"] = "1"', "turns the solved run on"),
])
def test_each_way_round_the_checker_is_flagged(tmp_path, code, why):
    _submit(tmp_path, "ann", ["import numpy as np", code])
    rows = course.flags(tmp_path).records()
    assert (rows[0]["student"], rows[0]["cell"]) == ("ann", 1)
    assert why in {r["why"] for r in rows}


def test_honest_work_and_the_course_own_locked_cells_are_not_flagged(tmp_path):
    _submit(tmp_path, "bob", ["mean = K_s @ np.linalg.solve(K, y)", "exercises.grade('posterior_mean', mean)",
                              "reveal_later = 1  # a name is not a call", "print(exercises.reveal('x'))"],
            locked={3})
    assert course.flags(tmp_path).rows == ()


def test_no_submissions_is_a_clear_error(tmp_path):
    with pytest.raises(course.CourseError, match="no submissions"):
        course.flags(tmp_path)


def test_course_list_gives_every_exercise_and_the_total(capsys):
    from gprpend import exercises
    from gprpend.cli import main

    assert main(["course", "list"]) == 0
    out = capsys.readouterr().out
    everything = exercises.all_exercises()
    assert f"{len(everything)} autograded exercises, {sum(e.points for e in everything)} points" in out
    assert all(e.name in out for e in everything)


def test_release_and_grade_without_a_course_folder_say_so(capsys):
    from gprpend.cli import main

    assert main(["course", "grade"]) == 2
    assert "needs --course DIR" in capsys.readouterr().err
