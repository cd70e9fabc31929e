"""Coursework from the book: student versions of chapters and automatic grading, built on nbgrader.

``python -m coursework release [CHAPTER ...]`` (``make assignments``) writes a student version of each chapter to
``assignments/<id>/``; ``python -m coursework grade SUBMISSIONS [CHAPTER ...]`` (``make grade``) grades a
directory of students' notebooks into ``grading/reports/``, each exercise in a process of its own
(``coursework.judge``, ``coursework.runner``). The book page *For instructors*
(``book/instructors.md``) is the user's guide; ``coursework/notebook.py`` documents the exercise markup.
"""

from coursework.notebook import Chapter, ChapterNotebook, Exercise, discover, read, resolve

__all__ = ["Chapter", "ChapterNotebook", "Exercise", "discover", "read", "resolve"]
