# Every ```python block of the README and docs/ runs as printed, from a folder laid out as the
# repository's top (a copy of pipelines/), with the package of this build.
import os
import re
import shutil
import subprocess
import sys

import pytest

from conftest import SOURCE


def blocks():
    docs = [SOURCE / "README.md"] + sorted((SOURCE / "docs").rglob("*.md"))
    out = []
    for doc in docs:
        text = doc.read_text()
        for m in re.finditer(r"^```python\n(.*?)^```$", text, re.S | re.M):
            line = text[: m.start()].count("\n") + 1
            out.append(pytest.param(m.group(1), id=f"{doc.relative_to(SOURCE)}:{line}"))
    return out


@pytest.mark.parametrize("code", blocks())
def test_the_block_runs(code, tmp_path):
    shutil.copytree(SOURCE / "pipelines", tmp_path / "pipelines",
                    ignore=shutil.ignore_patterns("out"))
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       text=True, env=dict(os.environ))
    assert p.returncode == 0, p.stderr


def test_there_are_blocks():
    assert len(blocks()) >= 2
