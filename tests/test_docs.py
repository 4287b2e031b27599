"""The examples in README.md and docs/ run, and the scenes they show validate."""

import re
import tomllib
from pathlib import Path

import pytest

from pipelines import scene_from_dict

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"```(\w+)\n(.*?)```", re.S)


def blocks(lang):
    for page in PAGES:
        for i, (kind, body) in enumerate(BLOCK.findall(page.read_text())):
            if kind == lang:
                yield pytest.param(body, id=f"{page.name}-{i}")


@pytest.mark.parametrize("code", list(blocks("python")))
def test_python_examples_run(code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "<docs>", "exec"), {})


@pytest.mark.parametrize("text", list(blocks("toml")))
def test_toml_scenes_validate(text):
    raw = tomllib.loads(text)
    if "scene" in raw:
        scene_from_dict(raw)
