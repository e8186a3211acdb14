"""Every ```python block of README.md runs as written.

Each block runs in a fresh interpreter, in a temporary folder that holds the repository's
``models/`` (the paths the README uses) and receives the files the block writes. A block
that reads the shared CAD corpus (it names ``NURBSGRID_CORPUS`` or ``corpus/``) runs
with ``NURBSGRID_CORPUS`` set and is skipped, with the reason, where there is none.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"

_FENCE = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)


def python_blocks(text: str) -> list[tuple[int, str]]:
    """(line number of the opening fence, code) of each ```python block."""
    return [(text.count("\n", 0, m.start()) + 1, m.group(1)) for m in _FENCE.finditer(text)]


BLOCKS = python_blocks(README.read_text(encoding="utf-8"))


def test_the_readme_has_python_blocks_and_the_extractor_finds_them_all():
    text = README.read_text(encoding="utf-8")
    assert len(BLOCKS) == text.count("```python") >= 1
    sample = "a\n```python\nx = 1\n```\ntext\n```bash\nls\n```\n```python\ny = 2\n\nz = 3\n```\n"
    assert python_blocks(sample) == [(2, "x = 1\n"), (9, "y = 2\n\nz = 3\n")]


@pytest.mark.parametrize("line, code", BLOCKS, ids=[f"README.md:{line}" for line, _ in BLOCKS])
def test_readme_block_runs_as_written(line, code, tmp_path, request):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(REPO)
    env["MPLBACKEND"] = "Agg"
    if "NURBSGRID_CORPUS" in code or "corpus/" in code:
        env["NURBSGRID_CORPUS"] = str(request.getfixturevalue("corpus"))
    (tmp_path / "models").symlink_to(REPO / "models", target_is_directory=True)
    script = tmp_path / f"readme_{line}.py"
    script.write_text(code, encoding="utf-8")
    done = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900
    )
    assert done.returncode == 0, f"README.md block at line {line} fails:\n{done.stderr[-3000:]}"
