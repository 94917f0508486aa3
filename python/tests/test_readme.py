"""The README's Python example runs as written (in an empty folder)."""

import os
import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_python_example_runs(tmp_path, capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert blocks, "no Python example in README.md"
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        for code in blocks:
            exec(compile(code, "README.md", "exec"), {})
    finally:
        os.chdir(here)
    printed = capsys.readouterr().out
    assert "x50_um" in printed
    assert (tmp_path / "out" / "py_run" / "x50.csv").is_file()
    assert (tmp_path / "out" / "py_slow" / "report.html").is_file()
