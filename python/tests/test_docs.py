"""The links of README.md and of the pages of docs/: every relative link names a file
that exists, every `#anchor` a heading of its page (GitHub's slugs), and the README
links every page of docs/. External links (`http:`, `https:`, `mailto:`) are not
fetched."""

from __future__ import annotations

import pathlib
import re
import unicodedata
import urllib.parse

import pytest

from conftest import ROOT

FENCE = re.compile(r"^\s*```.*?^\s*```[^\n]*$", flags=re.S | re.M)
CODE_SPAN = re.compile(r"`[^`]*`")
INLINE_LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]*)>?(?:\s+\"[^\"]*\")?\s*\)")
REFERENCE = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+\"[^\"]*\")?\s*$", flags=re.M)
HEADING = re.compile(r"^\s{0,3}(#{1,6})\s+(.*?)\s*#*\s*$", flags=re.M)
HTML_ANCHOR = re.compile(r"<a\s+(?:name|id)=\"([^\"]+)\"", flags=re.I)
SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")


def pages() -> list[pathlib.Path]:
    """README.md, then every page of docs/ in name order."""
    return [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))


def name(page: pathlib.Path) -> str:
    page = page.resolve()
    return page.relative_to(ROOT).as_posix() if page.is_relative_to(ROOT) else str(page)


def prose(text: str) -> str:
    """The text without its code blocks and code spans, where nothing is a link."""
    return CODE_SPAN.sub("", FENCE.sub("", text))


def slug(heading: str) -> str:
    """GitHub's anchor for a heading: the text as rendered (links as their text, no code
    marks), lowercased, every character but letters, marks, digits, connector
    punctuation (`_`), spaces and `-` dropped, spaces made `-`."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading).lower()
    kept = "".join(
        c
        for c in text
        if c in " -" or unicodedata.category(c)[0] in "LMN" or unicodedata.category(c) == "Pc"
    )
    return kept.replace(" ", "-")


def anchors(page: pathlib.Path) -> set[str]:
    """Every anchor of a page: its headings' slugs (a repeated slug gets -1, -2, … as on
    GitHub) and explicit `<a name=…>` / `<a id=…>`."""
    text = FENCE.sub("", page.read_text(encoding="utf-8"))
    seen: dict[str, int] = {}
    out = set(HTML_ANCHOR.findall(text))
    for _, heading in HEADING.findall(text):
        base = slug(heading)
        count = seen.get(base, 0)
        seen[base] = count + 1
        out.add(base if count == 0 else f"{base}-{count}")
    return out


def links(page: pathlib.Path) -> list[str]:
    text = prose(page.read_text(encoding="utf-8"))
    return INLINE_LINK.findall(text) + REFERENCE.findall(text)


def broken(page: pathlib.Path) -> list[str]:
    out = []
    for target in links(page):
        if not target or SCHEME.match(target):
            continue
        path, _, anchor = urllib.parse.unquote(target).partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.is_relative_to(ROOT.resolve()):
            out.append(f"{target}: outside the repository")
        elif not dest.exists():
            out.append(f"{target}: no file {name(dest)}")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            out.append(f"{target}: no heading #{anchor} in {name(dest)}")
    return out


@pytest.mark.parametrize("page", pages(), ids=name)
def test_relative_links_resolve(page: pathlib.Path) -> None:
    assert not broken(page), f"{name(page)}: broken links: {broken(page)}"


def test_the_readme_links_every_page() -> None:
    readme = ROOT / "README.md"
    linked = {
        (readme.parent / urllib.parse.unquote(t).partition("#")[0]).resolve()
        for t in links(readme)
        if t and not SCHEME.match(t)
    }
    missing = [name(p) for p in pages()[1:] if p.resolve() not in linked]
    assert not missing, f"README.md does not link {missing}"


def test_the_checker_sees_links_and_headings() -> None:
    # The checker's own rules, on the forms the pages use.
    assert slug("Macro/mini analysis (§3)") == "macromini-analysis-3"
    assert slug("Section 3: the macro/mini decomposition (`control::macro_mini`)") == (
        "section-3-the-macromini-decomposition-controlmacro_mini"
    )
    assert slug("Λ of several points") == "λ-of-several-points"
    assert slug("A [linked](x.md) heading") == "a-linked-heading"
    assert len(links(ROOT / "README.md")) >= len(pages()) - 1
    text = "a [page](docs/x.md#y), `[v; ω](not a link)`, <https://e.org>, [ext](https://e.org)"
    assert INLINE_LINK.findall(prose(text)) == ["docs/x.md#y", "https://e.org"]
