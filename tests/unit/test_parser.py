"""Parse and AST stages: lexical rules, literals, spans, L-system words and named syntax errors."""

from __future__ import annotations

import pytest

from procc.dsl import ast
from procc.dsl import parser as P
from procc.dsl.transform import parse_expression, parse_module
from procc.errors import LimitExceeded, ProcSyntaxError


def _value(text: str) -> ast.Expr:
    """The expression of the only statement of ``let a = TEXT``."""
    mod = parse_module(f"let a = {text}\n", "t.proc")
    (stmt,) = mod.statements
    assert isinstance(stmt, ast.Param)
    return stmt.value


def _successor(rule: str) -> list[str]:
    """The module texts of the successor of one production inside an L-system."""
    mod = parse_module(f"lsystem t {{\n  axiom A\n  rules {{\n    {rule}\n  }}\n}}\n", "t.proc")
    (decl,) = mod.statements
    assert isinstance(decl, ast.Decl)
    (rules,) = [e for e in decl.body.entries if isinstance(e, ast.RulesBlock)]
    (prod,) = rules.productions
    return [m.text for m in prod.successor.items]


# ---- comments -----------------------------------------------------------------------------------


def test_line_and_block_comments_are_ignored() -> None:
    text = ("// a header comment\n"
            "let a = 1 // trailing\n"
            "/* a block\n   over lines */ let b = /* inline */ 2\n")
    mod = parse_module(text, "t.proc")
    assert [(s.name, s.value.value) for s in mod.statements] == [("a", 1.0), ("b", 2.0)]
    assert mod.statements[1].span.line == 4          # the block comment kept the line count


def test_double_slash_inside_a_word_is_two_rolls() -> None:
    assert _successor("A -> B//") == ["B", "/", "/"]


def test_double_slash_after_white_space_is_a_comment() -> None:
    assert _successor("A -> B  // grow") == ["B"]


def test_block_comment_ends_a_word() -> None:
    assert _successor("A -> B[+A] /* note */") == ["B", "[", "+", "A", "]"]


# ---- literals -----------------------------------------------------------------------------------


@pytest.mark.parametrize("text, value", [
    ("1", 1.0), ("2.5", 2.5), ("1e-3", 0.001), (".5", 0.5), ("1E+2", 100.0), ("0.25e1", 2.5),
])
def test_numbers(text: str, value: float) -> None:
    num = _value(text)
    assert isinstance(num, ast.Num) and num.value == value


def test_negative_literal_is_folded() -> None:
    num = _value("-3")
    assert isinstance(num, ast.Num) and num.value == -3.0


def test_string_escapes() -> None:
    s = _value(r'"say \"hi\" \\ done"')
    assert isinstance(s, ast.Str) and s.value == 'say "hi" \\ done'


def test_vectors_with_two_and_three_items_and_a_trailing_comma() -> None:
    v3 = _value("[1, 2.5, -3,]")
    v2 = _value("[4, 5]")
    assert isinstance(v3, ast.Vector) and [x.value for x in v3.items] == [1.0, 2.5, -3.0]
    assert isinstance(v2, ast.Vector) and len(v2.items) == 2


def test_rgb_literal() -> None:
    c = _value('rgb "#88aa33"')
    assert isinstance(c, ast.Rgb) and c.hex == "#88aa33"


def test_booleans() -> None:
    assert [_value(w).value for w in ("on", "off", "true", "false")] == [True, False, True, False]


def test_spread_both_spellings() -> None:
    for text in ("5 ± 1", "5 +- 1"):
        e = _value(text)
        assert isinstance(e, ast.Spread)
        assert (e.center.value, e.half_width.value) == (5.0, 1.0)


# ---- structure and precedence ------------------------------------------------------------------


def test_power_binds_tighter_than_unary_minus() -> None:
    e = _value("-2^2")
    assert isinstance(e, ast.Unary) and e.op == "-"
    assert isinstance(e.operand, ast.BinOp) and e.operand.op == "^"


def test_power_is_right_associative() -> None:
    e = _value("2^3^2")
    assert isinstance(e, ast.BinOp) and e.op == "^"
    assert isinstance(e.left, ast.Num) and isinstance(e.right, ast.BinOp)


def test_property_word_is_a_name_where_only_a_name_fits() -> None:
    mod = parse_module("let angle = 3\nplace sphere(angle) at [angle, 0, 0]\n", "t.proc")
    assert mod.statements[0].name == "angle"
    call = mod.statements[1].item.shape.call
    assert isinstance(call.args[0], ast.Name) and call.args[0].parts == ("angle",)


def test_juxtaposed_values_with_separator_words() -> None:
    mod = parse_module("scene { size 800 x 600 }\n", "t.proc")
    (item,) = mod.statements[0].body.entries
    assert item.key == "size"
    assert [(a.value.value, a.sep) for a in item.args] == [(800.0, None), (600.0, "x")]


def test_spans_are_one_based_lines_and_columns() -> None:
    mod = parse_module("let a = 1\n  place sphere(radius) at [0, 1, 0]\n", "t.proc")
    place = mod.statements[1]
    assert (place.span.line, place.span.column) == (2, 3)
    arg = place.item.shape.call.args[0]
    assert (arg.span.line, arg.span.column, arg.span.end_column) == (2, 16, 22)


def test_parse_expression_spans_point_into_the_expression() -> None:
    e = parse_expression("1 + foo")
    assert isinstance(e, ast.BinOp)
    assert (e.right.span.column, e.right.span.end_column) == (5, 8)


def test_parse_expression_syntax_error_column_is_in_the_expression() -> None:
    with pytest.raises(ProcSyntaxError) as info:
        parse_expression("1 +", "<eval>")
    assert (info.value.span.line, info.value.span.column) == (1, 4)


def test_tokens_come_from_the_contextual_lexer() -> None:
    toks = P.tokens("place sphere(1) at [0, 0, 0] scale 2\n", "t.proc")
    assert [t.type for t in toks] == ["PLACE", "NAME", "LPAR", "NUMBER", "RPAR", "AT", "LSQB",
                                      "NUMBER", "COMMA", "NUMBER", "COMMA", "NUMBER", "RSQB",
                                      "SCALE", "NUMBER"]
    assert (toks[5].line, toks[5].column) == (1, 17)


def test_empty_file_parses_to_no_statements() -> None:
    assert parse_module("", "t.proc").statements == ()
    assert parse_module("// only a comment\n\n", "t.proc").statements == ()


# ---- limits and bad text -------------------------------------------------------------------------


def test_nul_byte_is_not_text() -> None:
    with pytest.raises(ProcSyntaxError, match="NUL") as info:
        parse_module("let a = 1\nlet\x00 b = 2\n", "t.proc")
    assert (info.value.span.line, info.value.span.column) == (2, 4)


def test_nesting_limit() -> None:
    deep = "[" * (P.MAX_NESTING + 1) + "]" * (P.MAX_NESTING + 1)
    with pytest.raises(LimitExceeded, match="nested more than"):
        parse_module(f"let a = {deep}\n", "t.proc")


# ---- named syntax errors -------------------------------------------------------------------------

_EXAMPLES = [(label, snippet) for label, snippets in P.SYNTAX_EXAMPLES.items()
             for snippet in snippets]


@pytest.mark.parametrize("label, snippet", _EXAMPLES,
                         ids=[f"{label[:24]}|{snippet[:30]}" for label, snippet in _EXAMPLES])
def test_each_labelled_snippet_gets_its_label(label: str, snippet: str) -> None:
    with pytest.raises(ProcSyntaxError) as info:
        P.parse(snippet, "t.proc")
    assert info.value.message.startswith(label), info.value.message
    assert info.value.span is not None and info.value.span.path == "t.proc"


def test_unclosed_vector_names_where_it_opened() -> None:
    with pytest.raises(ProcSyntaxError) as info:
        P.parse("material m {\n  color [1, 0, 0\n}\n", "t.proc")
    err = info.value
    assert err.message.startswith("unclosed '['")
    assert "line 2, column 9" in err.message
    assert (err.span.line, err.span.column) == (3, 1)      # at the '}' that found it


def test_unclosed_at_end_of_file_points_at_the_opener() -> None:
    with pytest.raises(ProcSyntaxError) as info:
        P.parse("let a = 1\nplace sphere(2 * (a + 1)\n", "t.proc")
    assert info.value.message.startswith("unclosed '('")
    assert (info.value.span.line, info.value.span.column) == (2, 13)


def test_misspelled_keyword_gets_a_did_you_mean() -> None:
    with pytest.raises(ProcSyntaxError) as info:
        P.parse("place sphere(1) at [0, 0, 0] matrial m\n", "t.proc")
    assert info.value.hint == "did you mean 'material'?"
    with pytest.raises(ProcSyntaxError) as info:
        P.parse("lsystm tree { }\n", "t.proc")
    assert info.value.hint == "did you mean 'lsystem'?"
    assert "found 'lsystm'" in info.value.message


def test_brackets_inside_strings_and_comments_do_not_count() -> None:
    with pytest.raises(ProcSyntaxError) as info:
        P.parse('let s = "([{"  // ( [\nlet v = [1, 2\n', "t.proc")
    assert info.value.message.startswith("unclosed '['")
    assert (info.value.span.line, info.value.span.column) == (2, 9)


def test_error_in_an_lsystem_word_is_located_in_the_file() -> None:
    text = "lsystem t {\n  axiom F\n  rules {\n    F -> F(1,)x\n  }\n}\n"
    with pytest.raises(ProcSyntaxError) as info:
        parse_module(text, "t.proc")
    assert info.value.message.startswith("in this L-system word")
    assert info.value.span.line == 4 and info.value.span.column >= 10


@pytest.mark.parametrize("text", ["1", "-2^2", "1 + 2 * sin(3)", "[1, 2, 3] * 2", "rand(1, 2)",
                                  "fbm(perlin, 0.5, 0.25, octaves: 3)", "1 +- 0.5",
                                  "x > 1 ? [1, 0, 0] : [0, 0, 1]", "angle + 1"])
def test_the_expression_parser_reads_expressions_as_the_language_does(text: str) -> None:
    """`procc eval` and -D use a parser of expressions only (fast to load); what it reads
    must be exactly what the whole-language parser reads, spans included."""
    from procc.dsl import transform
    fast = transform._fast_expression(text, "<e>")
    prefix = "let __expr__ = "
    whole = transform.parse_module(f"{prefix}{text}\n", "<e>").statements[0].value
    assert fast is not None
    assert fast == transform._shift_expr(whole, 1, -len(prefix) + 1)
