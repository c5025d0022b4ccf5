"""Read domain and problem files into the typed model (parse, then check)."""

from __future__ import annotations

from pathlib import Path

from flexrr.errors import InputError
from flexrr.lang import syntax as s
from flexrr.lang.check import check_domain, check_problem
from flexrr.lang.model import Domain, Problem
from flexrr.lang.parse import parse_file, parse_text


def _expect_domain(node: s.SDomain | s.SProblem, path: str) -> s.SDomain:
    if not isinstance(node, s.SDomain):
        raise InputError(path, node.pos.line, node.pos.column, "expected a domain, found a problem")
    return node


def _expect_problem(node: s.SDomain | s.SProblem, path: str) -> s.SProblem:
    if not isinstance(node, s.SProblem):
        raise InputError(path, node.pos.line, node.pos.column, "expected a problem, found a domain")
    return node


def load_domain(path: str | Path) -> Domain:
    """Parse and check a domain file."""
    return check_domain(_expect_domain(parse_file(path), str(path)), str(path))


def load_problem(path: str | Path, domain: Domain) -> Problem:
    """Parse and check a problem file against ``domain``."""
    return check_problem(_expect_problem(parse_file(path), str(path)), domain, str(path))


def domain_from_text(text: str, path: str = "<domain>") -> Domain:
    return check_domain(_expect_domain(parse_text(text, path), path), path)


def problem_from_text(text: str, domain: Domain, path: str = "<problem>") -> Problem:
    return check_problem(_expect_problem(parse_text(text, path), path), domain, path)
