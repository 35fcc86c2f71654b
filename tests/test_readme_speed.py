"""Every speed figure the README quotes is on the committed benchmark page
(results/bench/summary.md, written by `make bench`), and each paragraph quoting them links it.

A speed paragraph is one of the README's "## Speed" section, or any other paragraph that cites a
benchmark script (`bench/bench_*.py`), `make bench` or the page itself. Its figures are the
numbers with a time unit (ms, s), a ratio (×) or a rate (trials/s, plans per CPU second); a
range "0.29–0.32 s" is two figures. Each must appear on the page written the same way."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAGE = "results/bench/summary.md"

_NUM = r"\d+(?:\.\d+)?"
FIGURE = re.compile(rf"(?<![\w.])({_NUM})(?:\s?[–-]\s?({_NUM}))?(?:\s?(ms|s)|(×)|\s(trials/s|plans per CPU second))(?![\w/])")
CITES = re.compile(r"bench/bench_\w+\.py|make bench|results/bench/summary\.md")


def speed_paragraphs(readme: str) -> list[tuple[str, bool]]:
    """The README's paragraphs (blank-line separated blocks) that quote measured speed, each with
    whether it links the page (itself, or for the Speed section, the section does)."""
    out, section, speed_links = [], None, PAGE in readme.split("## Speed", 1)[-1].split("\n## ", 1)[0]
    for block in re.split(r"\n\s*\n", readme):
        head = re.match(r"#+\s+(.*)", block.strip())
        if head:
            section = head.group(1).strip()
            block = block.strip().split("\n", 1)[1] if "\n" in block.strip() else ""
        if block.strip() and (section == "Speed" or CITES.search(block)):
            out.append((block, PAGE in block or (section == "Speed" and speed_links)))
    return out


def figures(paragraph: str) -> list[str]:
    """Each figure of a paragraph as the page writes it ("12 ms", "0.54 s", "4.5×", "3.1 trials/s")."""
    text = re.sub(r"`[^`]*`", "", paragraph)  # file names and commands carry no figures
    out = []
    for m in FIGURE.finditer(text):
        unit = m.group(3) or m.group(4) or m.group(5)
        for num in filter(None, m.group(1, 2)):
            out.append(f"{num}×" if unit == "×" else f"{num} {unit}")
    return out


def unbacked(readme: str, page: str) -> list[str]:
    """The README's speed figures missing from the page, and speed paragraphs not linking it."""
    bad = []
    for para, links in speed_paragraphs(readme):
        figs = figures(para)
        if figs and not links:
            bad.append(f"does not link {PAGE}: {para[:70]!r}")
        # whole figures only: "3 s" is not found inside "1.03 s"
        bad += [f"{f!r} is not on the page ({para[:50]!r})" for f in figs
                if not re.search(rf"(?<![\d.]){re.escape(f)}", page)]
    return bad


def test_every_readme_speed_figure_is_on_the_committed_page():
    readme = (ROOT / "README.md").read_text()
    page = (ROOT / PAGE).read_text()
    assert speed_paragraphs(readme), "the README quotes no speed at all"
    assert unbacked(readme, page) == []


def test_the_check_finds_a_figure_the_page_lacks_and_a_missing_link():
    page = "| segment | 24 scenes | 15 ms | Open3D: 30 ms | 2.0× | 1.0 | trial 1.03 s |"
    readme = ("# T\n\n## Speed\n\nsegment takes 15 ms, 2.0× faster than Open3D "
              f"([page]({PAGE})).\n\n## Simulation\n\nElsewhere (`bench/bench_sim.py`): one trial takes 0.29–0.32 s, "
              "at most 3 s.\n")
    bad = unbacked(readme, page)
    assert any("'0.29 s'" in b for b in bad) and any("'0.32 s'" in b for b in bad)
    assert any("'3 s'" in b for b in bad)  # not taken from "1.03 s"
    assert any("does not link" in b for b in bad)
    assert not any("15 ms" in b or "2.0×" in b for b in bad)
    assert figures("3.1–3.4 trials/s, 403 plans per CPU second, 10k points, `bench/x 5 ms`") == [
        "3.1 trials/s", "3.4 trials/s", "403 plans per CPU second"]
