"""Every ``ehss`` sub-command's ``--help``: a one-line description and examples that the
parser accepts; ``--controllers`` spelt alike on compare and tune."""

from __future__ import annotations

import argparse
import shlex

import pytest

from orchestration.cli.main import make_parser


def subcommands() -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in make_parser()._actions
                  if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def examples(help_text: str) -> list[str]:
    """The command lines below ``examples:`` (comments dropped)."""
    block = help_text.split("\nexamples:\n", 1)[1]
    return [line.split("  #", 1)[0].strip() for line in block.splitlines() if line.strip()]


@pytest.mark.parametrize("name", sorted(subcommands()))
def test_help_has_a_description_and_examples_the_parser_accepts(name: str):
    parser = subcommands()[name]
    text = parser.format_help()
    description = text.split("\n\n")[1]
    assert description == parser.description and "\n" not in description.strip()
    assert description.endswith(".") and len(description) > 20
    found = examples(text)
    assert 1 <= len(found) <= 2
    for line in found:
        words = shlex.split(line)
        assert words[:2] == ["ehss", name], line
        make_parser().parse_args(words[1:])  # exits (SystemExit) on a bad example


@pytest.mark.parametrize("command", ["compare", "tune"])
@pytest.mark.parametrize("flag", ["--controllers", "--controller"])
def test_controllers_is_spelt_alike_and_the_singular_still_works(command: str, flag: str):
    args = make_parser().parse_args([command, "paper_no_load", flag, "asmc,pid"])
    assert args.controllers == "asmc,pid"
