"""How the CLI says which words of an instruction were used, mapped and ignored (docs/language.md)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from rich.markup import escape

from langboot.cli._common import console


def word_lines(mapped: Mapping[str, Sequence[str]], ignored: Sequence[str],
               suggestions: Mapping[str, Sequence[str]]) -> list[str]:
    """Rich-markup lines: each mapped form and what it stood for, each ignored word and
    its "did you mean" suggestions."""
    lines = []
    if mapped:
        lines.append("[cyan]understood as:[/] " + "; ".join(
            f"{escape(form)!s} -> {' | '.join(words)}" for form, words in mapped.items()))
    unknown = [w for w in ignored if w in suggestions]
    if unknown:
        lines.append("[yellow]ignored, unknown:[/] " + "; ".join(
            f"{escape(w)} (did you mean {', '.join(repr(s) for s in suggestions[w])}?)" if suggestions[w]
            else escape(w) for w in unknown))
    function = [w for w in ignored if w not in suggestions]
    if function:
        lines.append("[yellow]ignored, they name nothing the robot sees:[/] " + " ".join(escape(w) for w in function))
    return lines


def print_words(mapped: Mapping[str, Sequence[str]], ignored: Sequence[str],
                suggestions: Mapping[str, Sequence[str]]) -> None:
    """Print :func:`word_lines`."""
    for line in word_lines(mapped, ignored, suggestions):
        console.print(line)
