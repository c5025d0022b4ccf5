"""A numeric expression given on its own (a command-line objective such as ``(comm_cost)``)."""

from __future__ import annotations

from lark.exceptions import UnexpectedInput

from flexrr.errors import InputError
from flexrr.lang import model as m
from flexrr.lang import syntax as s
from flexrr.lang.check import _Checker, _Scope
from flexrr.lang.parse import _Builder, _parser, _syntax_error, precheck


def parse_expression(text: str, domain: m.Domain, problem: m.Problem, where: str = "<expression>") -> m.Expr:
    """Parse and check a ground numeric expression against ``domain`` and ``problem``."""
    if not text.strip():
        raise InputError(where, 1, 1, "empty expression")
    precheck(text, where)
    parser = _parser()
    try:
        tree = parser.parse(text.lower(), start="f_exp")
    except UnexpectedInput as exc:
        raise _syntax_error(parser, exc, where, text) from None
    node = _Builder(where).transform(tree)
    if not isinstance(node, (s.SNumber, s.SFluent, s.SArith, s.SVarExpr)):
        raise InputError(where, 1, 1, "expected a numeric expression such as (fuel plane1)")
    checker = _Checker(where)
    checker.load_domain_names(domain)
    objects = {**dict(domain.constants), **dict(problem.objects)}
    return checker.expr(node, _Scope({}, objects))
