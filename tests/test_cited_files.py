"""Every file the project's own text names exists in the repository: README.md, each
page of docs/, the CLI's help and ``twolink verify``'s output (the report that
``twolink reproduce`` writes is checked in tests/test_reproduce.py, on that module's
run).

What counts as naming a file: the target of a Markdown link ``[text](path)``
(resolved against the page's folder, as a Markdown viewer does), and any path with a
folder in it, ``docs/model.md`` or ``urdf/twolink.urdf``, in prose, backticks or code
blocks (resolved against the repository root or the page's folder). Not counted: URLs,
a path a command is told to write (after ``--out`` and the like), a placeholder such as
``DIR/report.md``, and a bare file name without a folder (``run.npz``, ``map.png``:
almost always a file a command writes).
"""

from __future__ import annotations

import argparse
import re
from collections.abc import Iterator
from pathlib import Path

import pytest

from twolink_pin.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("**/*.md"))]

_URL = re.compile(r"\b[a-z][a-z0-9+.-]*://\S+")
_LINK = re.compile(r"\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
_EXTENSION = r"(?:md|py|urdf|xml|png|svg|json|toml|ipynb|txt|html|js|css|csv|npz|zarr|yml|yaml|cfg|ini|sh|stl|dae|obj)"
_PATH = re.compile(r"(?<![\w./:@-])((?:\.{1,2}/)?(?:[\w.-]+/)+[\w-][\w.-]*\." + _EXTENSION + r")(?![\w/-])")
#: What a command or call is told to write follows one of these.
_WRITES = re.compile(r"(?:(?:^|\s)(?:--out|--output|--html|--plot|--store|--save|-o|>)\s+|out=Path\(|\.save\()[\"']?$")


def _placeholder(path: str) -> bool:
    """``DIR/report.md``, ``STORE/x.json``: a folder part in capitals stands for any folder."""
    return any(part.isupper() for part in path.split("/")[:-1])


def cited_paths(text: str) -> Iterator[tuple[str, str]]:
    """``(kind, path)`` for each file ``text`` names: kind ``"link"`` for a Markdown
    link's target, ``"path"`` for a path with a folder in it."""
    for target in _LINK.findall(text):
        if re.match(r"[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
            continue  # a URL, mailto: or an anchor of this page
        yield "link", target.split("#", 1)[0]
    prose = _URL.sub(" ", text)
    for match in _PATH.finditer(prose):
        path = match.group(1)
        if _placeholder(path) or _WRITES.search(prose[max(0, match.start() - 20):match.start()]):
            continue
        yield "path", path


def missing_files(text: str, folder: Path | None = ROOT) -> list[str]:
    """The files ``text`` names that do not exist. Links resolve against ``folder`` (they
    are not checked when it is ``None``), paths against the repository root or ``folder``."""
    missing = []
    for kind, path in cited_paths(text):
        if kind == "link":
            if folder is not None and not (folder / path).exists():
                missing.append(path)
        elif not (ROOT / path).exists() and not (folder is not None and (folder / path).exists()):
            missing.append(path)
    return sorted(set(missing))


def test_the_extractor_finds_a_missing_file() -> None:
    text = ("The equations are in `docs/model.md`; the lost page is `docs/no_such_page.md`, see also "
            "[the old one](urdf/missing.urdf#joint1), docs/also_missing.py §2 and ../shared/outside.md. "
            "Not files of the repository: https://example.org/docs/x.md, [a site](https://example.org/a.md), "
            "[this page](#top), `twolink simulate paper --out results/new.npz`, DIR/report.md, run.npz.")
    assert missing_files(text) == ["../shared/outside.md", "docs/also_missing.py", "docs/no_such_page.md",
                                   "urdf/missing.urdf"]
    assert ("path", "docs/model.md") in set(cited_paths(text))


def test_links_resolve_against_the_page_folder() -> None:
    text = "[the model](model.md), [the README](../README.md)"
    assert missing_files(text, ROOT / "docs") == []
    assert missing_files(text, ROOT) == ["../README.md", "model.md"]


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(ROOT)) for p in PAGES])
def test_every_file_a_page_names_exists(page: Path) -> None:
    assert missing_files(page.read_text(encoding="utf-8"), page.parent) == []


def test_the_readme_cites_the_model_document() -> None:
    cited = {path for _, path in cited_paths((ROOT / "README.md").read_text(encoding="utf-8"))}
    assert "docs/model.md" in cited


def _parsers(parser: argparse.ArgumentParser) -> Iterator[argparse.ArgumentParser]:
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _parsers(sub)


def test_every_file_the_cli_help_names_exists(monkeypatch) -> None:
    monkeypatch.setenv("COLUMNS", "200")  # argparse wraps at spaces, never inside a path; wide anyway
    helps = {p.prog: p.format_help() for p in _parsers(build_parser())}
    assert {"twolink", "twolink verify", "twolink reproduce", "twolink sweep run"} <= set(helps)
    assert {prog: missing_files(text, None) for prog, text in helps.items() if missing_files(text, None)} == {}
    assert "docs/model.md" in helps["twolink verify"] and "docs/model.md" in helps["twolink reproduce"]


def test_every_file_verify_names_exists(capsys) -> None:
    assert main(["verify", "--quick"]) == 0
    out = capsys.readouterr().out
    assert ("path", "docs/model.md") in set(cited_paths(out))
    assert missing_files(out, None) == []
