"""The property words are written in two places, the grammar's `key` rule and the schemas of
compiler/schema.py: this test keeps them in step (every word a schema accepts is a key the
parser reads, and every key is a property of some block), and keeps the declaration keywords
of the grammar equal to the kinds the schema and the generator registry know."""

from __future__ import annotations

import re

from procc.compiler import generators
from procc.compiler.schema import DECLS, SCENE, Schema
from procc.dsl.parser import grammar_text


def _words(schema: Schema, seen: set[int] | None = None) -> set[str]:
    seen = set() if seen is None else seen
    if id(schema) in seen:
        return set()
    seen.add(id(schema))
    out = set(schema)
    for sub in schema.values():
        if sub:
            out |= _words(sub, seen)
    return out


def _rule(name: str) -> set[str]:
    text = grammar_text()
    m = re.search(rf"^!?{name}:(.*?)(?=^\S|\Z)", text, re.M | re.S)
    assert m is not None, name
    return set(re.findall(r'"([a-z_0-9]+)"', m.group(1)))


# words the grammar reads with rules of their own (L-system words, `define { }`, IFS `p 0.5`,
# `matrix` as a map's modifier)
SPECIAL = _rule("chunk_key") | _rule("rules_key") | _rule("ignore_key") | {"define", "p", "matrix"}


def test_every_schema_word_is_a_grammar_key_and_back() -> None:
    schema_words = _words(SCENE) | set().union(*(_words(s) for s in DECLS.values()))
    keys = _rule("key") | SPECIAL
    assert schema_words - keys == set(), "schema words the grammar cannot read"
    assert keys - schema_words == set(), "grammar keys no block accepts"


def test_declaration_keywords_are_the_known_kinds() -> None:
    kinds = {k for cols in generators.MODULES.values() for k in cols[0]}
    assert set(DECLS) == kinds | {"material"}
    text = grammar_text()
    for kind in DECLS:
        assert f'"{kind}"' in text, kind
