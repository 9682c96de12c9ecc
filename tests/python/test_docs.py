"""Every ```python block of docs/python.md runs (from the source folder) without error; the
blocks check what they show with asserts."""
import re

import pytest

from conftest import SOURCE_DIR

BLOCKS = re.findall(r"^```python\n(.*?)^```", (SOURCE_DIR / "docs" / "python.md").read_text(),
                    flags=re.S | re.M)


def test_docs_have_python_blocks():
    assert len(BLOCKS) >= 8


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_docs_python_block_runs(monkeypatch, index):
    monkeypatch.chdir(SOURCE_DIR)
    exec(compile(BLOCKS[index], f"docs/python.md python block {index + 1}", "exec"), {"__name__": "__doc_block__"})
