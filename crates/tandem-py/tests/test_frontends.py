"""The same mistakes through every front end (``fixtures/frontends.toml``, which the command
line's tests run too): each bad name, file or setting raises ``tandem.Error`` with exactly
the table's message, its settings spelled as keyword arguments."""

import re
from pathlib import Path

import pytest
import tomllib

import tandem

TABLE = tomllib.loads(
    (Path(__file__).resolve().parents[3] / "fixtures" / "frontends.toml").read_text()
)


def spelled(message):
    """The table's message with its settings spelled as keywords: ``{max-memory}`` is
    ``max_memory=``, ``{epsilon=NaN}`` is ``epsilon=NaN``."""

    def keyword(m):
        inner = m.group(1)
        if "=" in inner:
            name, value = inner.split("=", 1)
            return f"{name.replace('-', '_')}={value}"
        return f"{inner.replace('-', '_')}="

    return re.sub(r"\{([a-z-]+(?:=[^}]*)?)\}", keyword, message)


def run(case):
    memory = {"max_memory": case["max_memory"]} if "max_memory" in case else {}
    if case["op"] == "load":
        tandem.load(case["model"], **memory)
    elif case["op"] == "solve":
        model = tandem.load(case["model"])
        tandem.solve(model, case["solver"], **case.get("settings", {}), **memory)
    elif case["op"] == "policy":
        model = tandem.load(case["model"])
        tandem.Policy.load(case["policy"], model, **memory)
    else:
        raise AssertionError(f"unknown op {case['op']}")


@pytest.mark.parametrize("case", TABLE["case"], ids=lambda c: c["name"])
def test_every_front_end_refuses_the_same_mistake_with_the_same_words(
    tmp_path, monkeypatch, tiger_path, case
):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tiger.pomdp").write_bytes(tiger_path.read_bytes())
    for name, text in case.get("files", {}).items():
        (tmp_path / name).write_text(text)
    for name, (text, times) in case.get("filler", {}).items():
        (tmp_path / name).write_text(text * times)
    with pytest.raises(tandem.Error) as e:
        run(case)
    assert str(e.value) == spelled(case["message"])
