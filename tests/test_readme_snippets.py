"""Every Python snippet of README.md type-checks with mypy, as a user's editor or CI
would check code copied from it: names defined, polyrl's API called with parameters it
has (the package ships ``py.typed``)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from mypy import api

pytestmark = pytest.mark.slow

README = Path(__file__).resolve().parents[1] / "README.md"


def test_every_python_snippet_of_the_readme_type_checks(tmp_path):
    snippets = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert len(snippets) >= 4
    files = []
    for i, code in enumerate(snippets):
        files.append(tmp_path / f"snippet_{i}.py")
        files[-1].write_text(code)
    # A control that calls the API wrongly, checked in the same run (mypy takes about a
    # minute here, most of it reading polyrl's dependencies): the check can fail.
    control = tmp_path / "control.py"
    control.write_text('import polyrl\npolyrl.train("Hopper-v5")\n')
    # Imports are followed for their types but only the files named are reported on;
    # libraries without type information are taken as Any.
    flags = ["--follow-imports=silent", "--ignore-missing-imports"]
    flags += ["--cache-dir", str(tmp_path / "mypy-cache")]
    out, err, code = api.run([*flags, *map(str, files), str(control)])
    errors = [line for line in out.splitlines() if ": error:" in line]
    assert code == 1, out + err
    assert errors == [f'{control}:2: error: Missing named argument "out" for "train"  [call-arg]']
