"""The docs as tests, Python's half (the command line's half is in
``crates/tandem-cli/tests/it/docs.rs``): every ``python`` block of README.md and
``docs/*.md`` runs, a file's blocks one after the other in one namespace, in a scratch
directory holding ``tiger.pomdp``; every ``toml sweep`` block is a sweep file
``tandem.sweep`` reads. A stale example fails here."""

import os
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
DOCS = [REPO / "README.md"] + sorted((REPO / "docs").glob("*.md"))
FENCE = re.compile(r"^```([^\n]*)\n(.*?)^```", re.S | re.M)


def blocks(path, info):
    text = path.read_text()
    return [m.group(2) for m in FENCE.finditer(text) if m.group(1).strip() == info]


@pytest.mark.parametrize("doc", [d for d in DOCS if blocks(d, "python")], ids=lambda d: d.name)
def test_every_python_block_runs(tmp_path, monkeypatch, tiger_path, doc):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tiger.pomdp").write_bytes(tiger_path.read_bytes())
    namespace = {"__name__": f"docs_{doc.stem}"}
    for i, code in enumerate(blocks(doc, "python")):
        exec(compile(code, f"{doc.name}, python block {i + 1}", "exec"), namespace)


@pytest.mark.parametrize(
    "doc", [d for d in DOCS if blocks(d, "toml sweep")], ids=lambda d: d.name
)
def test_every_sweep_file_in_the_docs_is_a_sweep(tmp_path, doc):
    from tandem.sweep import Sweep

    for i, text in enumerate(blocks(doc, "toml sweep")):
        path = tmp_path / f"sweep-{i}.toml"
        path.write_text(text)
        sweep = Sweep.from_toml(path)
        assert sweep.tasks(), f"{doc.name}: sweep {i + 1} has no tasks"
