"""The property words are written in two places, the grammar's `key` rule and the declarations
(compiler/schema.py for the scene and materials, ``declare(...)`` in each generator module):
this test keeps them in step (every word a block accepts is a key the parser reads, and every
key is a property of some block), keeps the declaration keywords of the grammar equal to the
kinds the generator registry knows, and checks that every kind is declared and built."""

from __future__ import annotations

import re

from procc.compiler import generators
from procc.compiler.plugin import GENERATORS
from procc.compiler.schema import SCENE, Schema, block, declaration_kinds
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
    schema_words = _words(SCENE) | set().union(*(_words(block(k).schema)
                                                 for k in declaration_kinds()))
    keys = _rule("key") | SPECIAL
    assert schema_words - keys == set(), "schema words the grammar cannot read"
    assert keys - schema_words == set(), "grammar keys no block accepts"


def test_declaration_keywords_are_the_known_kinds() -> None:
    kinds = {k for cols in generators.MODULES.values() for k in cols[0]}
    assert set(declaration_kinds()) == kinds | {"material"}
    assert set(generators.KINDS) == set(GENERATORS) == kinds
    text = grammar_text()
    for kind in declaration_kinds():
        assert f'"{kind}"' in text, kind


def test_declarations_are_consistent() -> None:
    """Sub-blocks, option words and runtime names name properties the kind declares."""
    for name, kind in generators.KINDS.items():
        words = _words(kind.schema)
        assert kind.symbolic <= words, (name, kind.symbolic - words)
        for (where, prop), names in kind.runtime.items():
            assert prop in words and names, (name, where, prop)
        for prop, default in kind.defaults.items():
            assert prop in kind.properties and prop not in kind.blocks, (name, prop)
