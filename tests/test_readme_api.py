"""The README's Python API example runs as written and prints what the README shows."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _section(text: str, title: str) -> str:
    start = text.index(f"## {title}\n")
    end = text.find("\n## ", start + 1)
    return text[start:end if end > 0 else None]


def test_the_python_api_example_runs_and_prints_what_the_readme_shows():
    sec = _section(README.read_text(encoding="utf-8"), "Python API")
    code = re.search(r"```python\n(.*?)```", sec, re.S).group(1)
    shown = re.search(r"```python\n.*?```\n```\n(.*?)```", sec, re.S).group(1)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md (Python API)", "exec"), {"__name__": "readme"})
    assert out.getvalue() == shown
