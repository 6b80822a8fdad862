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


def test_the_python_api_examples_run_and_print_what_the_readme_shows():
    """Every ``python`` block of the section, each followed by the output it prints, runs in
    its own namespace and prints exactly that."""
    sec = _section(README.read_text(encoding="utf-8"), "Python API")
    examples = re.findall(r"```python\n(.*?)```\n```\n(.*?)```", sec, re.S)
    assert len(examples) >= 3, "the calibration, the tower flyby, the wind box and diagnosis"
    assert len(examples) == sec.count("```python"), "a python block without its output"
    for k, (code, shown) in enumerate(examples, 1):
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(code, f"README.md (Python API, example {k})", "exec"),
                 {"__name__": "readme"})
        assert out.getvalue() == shown, f"example {k}"
