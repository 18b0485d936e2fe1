"""Evaluate stage kernel: parallel rewriting of L-system words (DOL, contextual, parametric, stochastic).

A word is a structure of arrays (:class:`Word`): int32 module ids, a float64 parameter matrix
padded with NaN, and an int8 parameter count per module. One derivation step
(:func:`derive_step`) rewrites every module in parallel, with no Python loop over modules:

* pure DOL grammars (context-free, no parameters, guards or probabilities) gather from per-id
  successor tables (padded rows and a mask, or repeated start offsets plus a running index);
  :func:`derive` goes further and builds each step from letter expansions
  E_i(a) = concat(E_{i-1}(b) for b in succ(a)), i.e. a few large block copies per step;
* context-free deterministic grammars without guards (ABOP's Fig 2.6 trees, say) are derived
  by :func:`derive` straight into the final word: the production rewriting a module then
  depends only on its (id, arity), so expansion lengths are a small table, every created
  module's final position is known when it is created, and each module of the final word is
  written exactly once (ids and arities by letter expansions, parameters by one scatter per
  successor slot and level) -- no intermediate word is copied;
* every other grammar is rewritten production by production: all instances of a predecessor are
  selected at once, contexts are matched through bracket-aware neighbour arrays, the guard and
  each successor argument are evaluated once as array expressions, every module is repeated
  over its output block and the successor modules are scattered into the blocks.

Bracket structure (ABOP p. 32) is :class:`Branches`: cumulative sums of +1/-1 and one stable
radix sort that groups every branch's own axis, from which the left neighbour toward the root,
the right neighbour along the axis, matching brackets and sums over ancestors are O(N) array
passes (context matching uses it; the turtle builds its state tree from the brackets alone
and uses Branches only for the nesting of polygons).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import math

import numpy as np

__all__ = [
    "Alphabet",
    "Branches",
    "CtxModule",
    "Expr",
    "Grammar",
    "GrowthLimit",
    "Nearest",
    "PathSum",
    "Production",
    "SuccModule",
    "Word",
    "check_word",
    "derive",
    "derive_step",
    "make_word",
    "word_to_text",
]

Expr = Callable[[Mapping[str, np.ndarray], int], np.ndarray | float]
"""``fn(env, n)``: env maps formal names to float64 arrays of shape (n,); returns (n,) or a scalar."""

MAX_DECOMPOSE_ROUNDS = 16


# ----------------------------------------------------------------------------------------------
# data model


@dataclass(frozen=True, slots=True)
class Word:
    """A word of modules as a structure of arrays.

    Attributes
    ----------
    ids : ndarray of int32, shape (N,)
        Module ids (indices into :attr:`Alphabet.names`).
    params : ndarray of float64, shape (N, P)
        Parameters, P = max arity present (may be 0); unused slots are NaN.
    nparams : ndarray of int8, shape (N,)
        Number of parameters each module carries.
    """

    ids: np.ndarray
    params: np.ndarray
    nparams: np.ndarray

    def __len__(self) -> int:
        return int(self.ids.shape[0])


@dataclass(frozen=True, slots=True)
class Alphabet:
    """Module names by id and the ids of the branch brackets."""

    names: tuple[str, ...]
    push: int
    pop: int


@dataclass(frozen=True, slots=True)
class CtxModule:
    """One module of a context pattern; ``formals`` bind its parameters by name."""

    id: int
    formals: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class SuccModule:
    """One module of a successor; one :data:`Expr` per parameter of the new module."""

    id: int
    args: tuple[Expr, ...] = ()


@dataclass(frozen=True, slots=True)
class Production:
    """One production ``left < pred(formals) > right : guard -> successor : prob``.

    ``left`` is in written order (nearest module last); ``right`` is in written order and may
    contain the strings ``'['`` and ``']'`` for bracketed right contexts such as ``G[H]M``.
    A predecessor or context module with formals matches only modules carrying exactly that many
    parameters; one without formals matches a module of any arity.
    """

    pred: int
    formals: tuple[str, ...] = ()
    left: tuple[CtxModule, ...] | None = None
    right: tuple[CtxModule | str, ...] | None = None
    guard: Expr | None = None
    successor: tuple[SuccModule, ...] = ()
    prob: float | None = None


@dataclass(frozen=True, slots=True)
class Grammar:
    """Productions in written order over an alphabet; ``ignore`` ids are skipped by contexts."""

    alphabet: Alphabet
    productions: tuple[Production, ...]
    ignore: frozenset[int] = frozenset()


class GrowthLimit(ValueError):
    """A derivation step would produce more modules than allowed.

    Attributes
    ----------
    predicted : int
        Exact length the step would have produced.
    limit : int
        The ``max_modules`` limit in force.
    step : int or None
        1-based derivation step, when known (set by :func:`derive`).
    """

    def __init__(self, predicted: int, limit: int = -1, step: int | None = None) -> None:
        self.predicted = int(predicted)
        self.limit = int(limit)
        self.step = step
        where = f"step {step} " if step is not None else "the step "
        bound = f" (limit {self.limit:,})" if self.limit >= 0 else ""
        super().__init__(
            f"L-system growth limit: {where}would produce {self.predicted:,} modules{bound}"
        )

    def __reduce__(self) -> tuple[type, tuple[int, int, int | None]]:
        return (GrowthLimit, (self.predicted, self.limit, self.step))


# ----------------------------------------------------------------------------------------------
# word helpers


def make_word(ids: Sequence[int], params_list: Sequence[Sequence[float]] | None = None) -> Word:
    """Build a :class:`Word` from Python lists (axioms, tests).

    Parameters
    ----------
    ids : sequence of int, length N
        Module ids.
    params_list : sequence of sequences of float, length N, optional
        Parameters of each module (empty tuple for none). Default: no parameters.
    """
    n = len(ids)
    plist = [tuple(p) for p in params_list] if params_list is not None else [()] * n
    if len(plist) != n:
        raise ValueError(f"make_word: {n} ids but {len(plist)} parameter tuples")
    arity = np.fromiter((len(p) for p in plist), dtype=np.int64, count=n)
    if n and arity.max() > 127:
        raise ValueError("make_word: a module carries more than 127 parameters")
    width = int(arity.max()) if n else 0
    params = np.full((n, width), np.nan)
    for i, p in enumerate(plist):
        params[i, : len(p)] = p
    return Word(np.asarray(ids, dtype=np.int32).reshape(n), params, arity.astype(np.int8))


def word_to_text(word: Word, alphabet: Alphabet, fmt: str = "%g") -> str:
    """Print a word as ``F(2)?P(0,2,0)-A``: names concatenated, parameters as ``(p1,p2)``.

    Parameters
    ----------
    word : Word
        N modules.
    alphabet : Alphabet
        Names by id.
    fmt : str
        printf-style format of one parameter.
    """
    check_word(word, len(alphabet.names))
    names = np.asarray(alphabet.names, dtype=np.str_)
    texts = names[word.ids].astype(object)
    for k in np.unique(word.nparams):
        if k == 0:
            continue
        sel = np.flatnonzero(word.nparams == k)
        piece = np.strings.add(names[word.ids[sel]], "(")
        for j in range(int(k)):
            sep = "," if j < k - 1 else ")"
            piece = np.strings.add(np.strings.add(piece, np.strings.mod(fmt, word.params[sel, j])), sep)
        texts[sel] = piece
    return "".join(texts.tolist())


def check_word(word: Word, n_ids: int) -> None:
    """Validate array shapes, dtypes and the id range (0..n_ids-1) of a word; raise ValueError."""
    ids, params, nparams = word.ids, word.params, word.nparams
    if ids.ndim != 1 or ids.dtype != np.int32:
        raise ValueError(f"word ids must be a 1-D int32 array, got {ids.dtype} {ids.shape}")
    n = ids.shape[0]
    if params.ndim != 2 or params.shape[0] != n or params.dtype != np.float64:
        raise ValueError(f"word params must be float64 of shape ({n}, P), got {params.dtype} {params.shape}")
    if nparams.shape != (n,) or nparams.dtype != np.int8:
        raise ValueError(f"word nparams must be int8 of shape ({n},), got {nparams.dtype} {nparams.shape}")
    if n and (ids.min() < 0 or ids.max() >= n_ids):
        raise ValueError(f"word contains module ids outside 0..{n_ids - 1}")
    if n and (nparams.min() < 0 or nparams.max() > params.shape[1]):
        raise ValueError("word nparams exceed the width of its parameter matrix")


# ----------------------------------------------------------------------------------------------
# bracket structure (shared with the turtle)


def _last_marked(mask: np.ndarray) -> np.ndarray:
    """For every index k, the largest j <= k with mask[j] (-1 if none); int64 (N,)."""
    where = np.flatnonzero(mask)
    count = np.cumsum(mask, dtype=np.int64)
    return np.where(count > 0, where[np.maximum(count - 1, 0)] if where.size else -1, -1)


def _next_marked(mask: np.ndarray) -> np.ndarray:
    """For every index k, the smallest j > k with mask[j] (N if none); int64 (N,)."""
    n = mask.shape[0]
    where = np.append(np.flatnonzero(mask), n)
    return where[np.cumsum(mask, dtype=np.int64)]


@dataclass(frozen=True, slots=True)
class PathSum:
    """Sums over the ancestors-or-self of positions, as word-order events (see Branches.path_sum).

    Attributes
    ----------
    rank : ndarray of int64, shape (N,)
        Index of the last event at or before each position (-1: none).
    cum : ndarray, shape (k, E + 1)
        Running sum of each of the k components over the events, after a leading zero.
    vector : bool
        Whether the summed values were (K, k) rather than (K,).
    """

    rank: np.ndarray
    cum: np.ndarray
    vector: bool

    def at(self, q: np.ndarray) -> np.ndarray:
        """Sums at positions ``q`` (K,): shape (K, k), or (K,) for scalar values."""
        j = self.rank[q] + 1
        return self.cum[:, j].T if self.vector else self.cum[0, j]


@dataclass(frozen=True, slots=True)
class Nearest:
    """Nearest marked ancestor-or-self of positions (see Branches.nearest), read with ``at``.

    Attributes
    ----------
    branches : Branches
    own : ndarray of int64, shape (N,)
        In axis order: the latest marked module on the entry's own axis at or before it, -1.
    entry : ndarray of int64, shape (B,)
        For every ``[``: the answer for the state just before it.
    """

    branches: Branches
    own: np.ndarray
    entry: np.ndarray

    def at(self, q: np.ndarray) -> np.ndarray:
        """Answers (K,) int64 for positions ``q`` (K,); -1 where none or q < 0."""
        br = self.branches
        safe = np.maximum(q, 0)
        own = np.where(q >= 0, self.own[br.inv[safe]], -1)
        if not self.entry.size:
            return own
        b = br.branch[safe]
        up = np.where(b >= 0, self.entry[br.push_rank[np.maximum(b, 0)]], -1)
        return np.where((own < 0) & (q >= 0), up, own)


@dataclass(frozen=True, slots=True)
class Branches:
    """Bracket structure of a word: O(N) array passes plus one stable sort (radix for depth < 32767).

    The word's state tree (ABOP p. 32): the state before position i is the state after i-1,
    and the state after ``]`` is the one before its ``[``. Positions are grouped by *axis*:
    sorting by (depth, position), where a bracket counts at the depth of the branch it
    delimits, puts every branch's own axis -- its ``[``, the modules directly on it, its ``]``
    -- in one contiguous run, with lateral sub-branches elsewhere.

    Attributes
    ----------
    n : int
        Word length N.
    is_push, is_pop : ndarray of bool, shape (N,)
    order : ndarray of int64, shape (N,)
        Positions in axis order.
    branch : ndarray of int64, shape (N,)
        The ``[`` opening the axis a position lies on (a ``[`` itself, the matching ``[`` for a
        ``]``), -1 on the main axis.
    match : ndarray of int64, shape (N,)
        Matching bracket of ``[`` (N if never closed) and ``]``; -1 for other modules.
    push_rank : ndarray of int64, shape (N,)
        Number of ``[`` before or at each position, minus one.
    axis_start : ndarray of int64, shape (N,)
        In axis order, the index of the last bracket at or before each entry (-1: none).
    inv : ndarray of int64, shape (N,)
        Axis-order index of every position (inverse of ``order``).
    """

    n: int
    is_push: np.ndarray
    is_pop: np.ndarray
    order: np.ndarray
    branch: np.ndarray
    match: np.ndarray
    push_rank: np.ndarray
    axis_start: np.ndarray
    inv: np.ndarray

    @classmethod
    def build(cls, is_push: np.ndarray, is_pop: np.ndarray, symbols: str = "[]") -> Branches:
        """Structure of a word given its bracket masks (bool (N,)).

        A ``[`` that is never closed is allowed (its branch runs to the end).

        Raises
        ------
        ValueError
            On a closing symbol without its opening one (``symbols`` names them).
        """
        n = is_push.shape[0]
        depth = np.cumsum(is_push.astype(np.int64) - is_pop)
        if n and depth.min() < 0:
            bad = int(np.argmax(depth < 0))
            raise ValueError(f"unbalanced brackets: '{symbols[1]}' at module {bad} "
                             f"has no matching '{symbols[0]}'")
        key = depth + is_pop            # a bracket counts at the depth of the branch it delimits
        small = n == 0 or key.max() < np.iinfo(np.int16).max
        order = np.argsort(key.astype(np.int16) if small else key, kind="stable")  # radix sort
        del key, depth
        opener = _last_marked(is_push[order])          # in axis order; -1 on the main axis
        inv = np.empty(n, np.int64)
        inv[order] = np.arange(n)
        branch = np.where(opener >= 0, order[np.maximum(opener, 0)], -1)[inv]
        match = np.full(n, -1, np.int64)
        match[is_push] = n
        pops = np.flatnonzero(is_pop)
        match[pops] = branch[pops]
        match[branch[pops]] = pops
        push_rank = np.cumsum(is_push, dtype=np.int64) - 1
        axis_start = _last_marked((is_push | is_pop)[order])
        return cls(n, is_push, is_pop, order, branch, match, push_rank, axis_start, inv)

    def nearest(self, mark: np.ndarray) -> Nearest:
        """Nearest marked ancestor-or-self of every position: the marked module whose state the
        state after the position descends from (for ``[`` / ``]``: the one before the ``[``).

        Parameters
        ----------
        mark : ndarray of bool, shape (N,)
            Marked modules (brackets must not be marked).

        Returns
        -------
        Nearest
            ``.at(q)`` gives int64 positions, -1 where there is none.
        """
        order = self.order
        last = _last_marked(mark[order])
        own = np.where(last > self.axis_start, order[np.maximum(last, 0)], -1)
        return Nearest(self, own, self._entries(own))

    def _entries(self, own: np.ndarray) -> np.ndarray:
        """Nearest marked ancestor of the state before every ``[`` (int64 (B,)), by pointer
        jumping over branches whose own axis has no mark before the ``[``."""
        openers = np.flatnonzero(self.is_push)
        prev = np.maximum(openers - 1, 0)
        value = np.where(openers > 0, own[self.inv[prev]], -1)
        up = self.branch[prev]
        nxt = np.where((openers > 0) & (value < 0) & (up >= 0), self.push_rank[np.maximum(up, 0)], -1)
        act = np.flatnonzero(nxt >= 0)
        while act.size:
            j = nxt[act]
            value[act] = value[j]
            nxt[act] = nxt[j]
            act = act[nxt[act] >= 0]
        return value

    def path_sum(self, at: np.ndarray, values: np.ndarray) -> PathSum:
        """Sum of ``values`` over the ancestors-or-self of every position.

        Parameters
        ----------
        at : ndarray of int64, shape (K,)
            Sorted positions of modules (not brackets) carrying a value.
        values : ndarray, shape (K,) or (K, k)

        Returns
        -------
        PathSum
            A word-order running sum over ``at`` and every closed ``]``, where each ``]``
            cancels what its branch's own axis added (nested branches cancel themselves).
        """
        n = self.n
        k = int(np.prod(values.shape[1:], dtype=np.int64))
        cols = values.reshape(values.shape[0], k).T               # (k, K), k = 1 for 1-D values
        events = np.zeros(n, bool)
        events[at] = True
        events |= self.is_pop
        rank = np.cumsum(events, dtype=np.int64) - 1
        arr = np.zeros((cols.shape[0], int(rank[-1]) + 2 if n else 1), values.dtype)
        arr[:, rank[at] + 1] = cols
        pops = np.flatnonzero(self.is_pop)
        if pops.size:
            inside = self.branch[at] >= 0
            which = self.push_rank[self.branch[at[inside]]]
            n_branches = int(self.push_rank[-1]) + 1
            for c in range(cols.shape[0]):
                own = np.bincount(which, weights=cols[c, inside], minlength=n_branches)
                arr[c, rank[pops] + 1] = -own[self.push_rank[self.match[pops]]]
        return PathSum(rank, np.cumsum(arr, axis=1), values.ndim > 1)

    def next_on_axis(self, mark: np.ndarray) -> np.ndarray:
        """Next marked module along each position's axis, skipping lateral branches.

        For a ``[`` this is the first marked module on its branch's axis. There is none across
        the ``]`` that ends the axis, nor at the end of the word.

        Returns
        -------
        ndarray of int64, shape (N,), -1 where there is none.
        """
        order = self.order
        ms = mark[order]
        stop = ms | (self.is_push | self.is_pop)[order]
        nxt = _next_marked(stop)
        hit = nxt < self.n
        ok = hit & ms[np.where(hit, nxt, 0)] if self.n else hit
        out = np.empty(self.n, np.int64)
        out[order] = np.where(ok, order[np.where(hit, nxt, 0)], -1)
        return out


# ----------------------------------------------------------------------------------------------
# grammar compilation


@dataclass(frozen=True, slots=True)
class _Table:
    """Successor tables of a pure DOL grammar: id -> flat[start[id] : start[id] + length[id]]."""

    flat: np.ndarray     # int32 (total successor length,)
    start: np.ndarray    # int64 (n_ids,)
    length: np.ndarray   # int64 (n_ids,)
    has_rule: np.ndarray  # bool (n_ids,)
    padded: np.ndarray   # int32 (n_ids, Lmax): successors left-aligned
    mask: np.ndarray     # bool (n_ids, Lmax): which padded entries are real


@dataclass(frozen=True, slots=True)
class _Plan:
    """A validated grammar: productions grouped by predecessor, plus a DOL table when possible."""

    grammar: Grammar
    n_ids: int
    groups: tuple[tuple[int, tuple[int, ...]], ...]
    table: _Table | None


def _check_id(i: int, n_ids: int, what: str) -> None:
    if not 0 <= int(i) < n_ids:
        raise ValueError(f"{what}: module id {i} is outside the alphabet (0..{n_ids - 1})")


def _check_production(k: int, prod: Production, alphabet: Alphabet) -> None:
    """Validate one production's ids, formals, right-context brackets and probability."""
    n_ids = len(alphabet.names)
    what = f"production {k + 1}"
    _check_id(prod.pred, n_ids, what)
    names = list(prod.formals)
    for cm in (prod.left or ()):
        _check_id(cm.id, n_ids, what)
        names += cm.formals
    depth = 0
    for el in (prod.right or ()):
        if isinstance(el, str):
            if el not in ("[", "]"):
                raise ValueError(f"{what}: right context may contain only modules, '[' and ']', got {el!r}")
            depth += 1 if el == "[" else -1
            if depth < 0:
                raise ValueError(f"{what}: right context has a ']' without a matching '['")
        else:
            _check_id(el.id, n_ids, what)
            names += el.formals
    if len(set(names)) != len(names):
        raise ValueError(f"{what}: a parameter name is bound twice in the predecessor or contexts")
    for sm in prod.successor:
        _check_id(sm.id, n_ids, what)
        if len(sm.args) > 127:
            raise ValueError(f"{what}: a successor module has more than 127 parameters")
    if prod.prob is not None and not (np.isfinite(prod.prob) and prod.prob >= 0):
        raise ValueError(f"{what}: probability must be a finite number >= 0, got {prod.prob}")


def _is_dol(prod: Production) -> bool:
    return (not prod.formals and not prod.left and not prod.right and prod.guard is None
            and prod.prob is None and all(not sm.args for sm in prod.successor))


def _dol_table(grammar: Grammar) -> _Table:
    """Per-id successor arrays of a DOL grammar (first production per predecessor wins)."""
    n_ids = len(grammar.alphabet.names)
    succ: list[list[int]] = [[i] for i in range(n_ids)]
    has_rule = np.zeros(n_ids, bool)
    for prod in grammar.productions:
        if not has_rule[prod.pred]:
            has_rule[prod.pred] = True
            succ[prod.pred] = [sm.id for sm in prod.successor]
    length = np.array([len(s) for s in succ], np.int64)
    start = np.concatenate(([0], np.cumsum(length)[:-1])).astype(np.int64)
    flat = np.array([i for s in succ for i in s], np.int32)
    width = max(int(length.max()), 1)
    mask = np.arange(width)[None, :] < length[:, None]
    padded = np.zeros((n_ids, width), np.int32)
    padded[mask] = flat
    return _Table(flat, start, length, has_rule, padded, mask)


def _compile(grammar: Grammar) -> _Plan:
    """Validate a grammar and group its productions by predecessor (written order kept)."""
    alphabet = grammar.alphabet
    n_ids = len(alphabet.names)
    _check_id(alphabet.push, n_ids, "alphabet '['")
    _check_id(alphabet.pop, n_ids, "alphabet ']'")
    if alphabet.push == alphabet.pop:
        raise ValueError("alphabet: '[' and ']' must be different modules")
    for i in grammar.ignore:
        _check_id(i, n_ids, "ignore list")
    groups: dict[int, list[int]] = {}
    for k, prod in enumerate(grammar.productions):
        _check_production(k, prod, alphabet)
        groups.setdefault(int(prod.pred), []).append(k)
    prods = grammar.productions
    dol = all(_is_dol(p) for p in prods)
    return _Plan(
        grammar=grammar,
        n_ids=n_ids,
        groups=tuple((pred, tuple(ks)) for pred, ks in groups.items()),
        table=_dol_table(grammar) if dol else None,
    )


# ----------------------------------------------------------------------------------------------
# context matching


class _Contexts:
    """Neighbour arrays of one word for context matching, built once per step on first use."""

    def __init__(self, word: Word, grammar: Grammar) -> None:
        ids = word.ids
        a = grammar.alphabet
        self.ids, self.push = ids, a.push
        br = Branches.build(ids == a.push, ids == a.pop)
        brackets = br.is_push | br.is_pop
        ignored = np.isin(ids, np.fromiter(grammar.ignore, np.int32, len(grammar.ignore)))
        mark = ~brackets & ~ignored
        self.match = br.match
        self.left = br.nearest(mark)         # left neighbour of i: nearest marked at i - 1
        self.right = br.next_on_axis(mark)
        n = ids.shape[0]
        self.visible = np.append(np.flatnonzero(brackets | ~ignored), n)

    def left_neighbour(self, at: np.ndarray) -> np.ndarray:
        """Left context neighbour (toward the root) of positions ``at``; -1 where none."""
        return self.left.at(np.where(at > 0, at - 1, -1))

    def right_neighbour(self, at: np.ndarray) -> np.ndarray:
        """Next module along the axis of ``at`` (skipping lateral branches and ignored modules)."""
        return np.where(at >= 0, self.right[np.maximum(at, 0)], -1)

    def next_visible(self, start: np.ndarray) -> np.ndarray:
        """First position >= ``start`` that is a bracket or a non-ignored module; N if none."""
        j = np.searchsorted(self.visible, start, side="left")
        return self.visible[np.minimum(j, self.visible.size - 1)]


Binding = dict[str, tuple[np.ndarray, int]]


def _module_ok(word: Word, at: np.ndarray, cm: CtxModule) -> np.ndarray:
    """Whether positions ``at`` (-1 = none) hold module ``cm`` with a fitting parameter count."""
    safe = np.maximum(at, 0)
    ok = (at >= 0) & (word.ids[safe] == cm.id)
    if cm.formals:
        ok &= word.nparams[safe] == len(cm.formals)
    return ok


def _bind(binding: Binding, at: np.ndarray, formals: tuple[str, ...]) -> None:
    for k, name in enumerate(formals):
        binding[name] = (at, k)


def _match_left(word: Word, ctx: _Contexts, cpos: np.ndarray, left: tuple[CtxModule, ...],
                binding: Binding) -> np.ndarray:
    """Match a left context (nearest module last) for candidates ``cpos``; bool (n,)."""
    ok = np.ones(cpos.shape, bool)
    cur = cpos
    for cm in reversed(left):
        cur = ctx.left_neighbour(np.where(ok, cur, -1))
        ok &= _module_ok(word, cur, cm)
        _bind(binding, cur, cm.formals)
    return ok


def _match_right(word: Word, ctx: _Contexts, cpos: np.ndarray,
                 right: tuple[CtxModule | str, ...], binding: Binding) -> np.ndarray:
    """Match a (possibly bracketed) right context for candidates ``cpos``; bool (n,).

    The cursor is (axis position, last matched element). A module follows the axis; ``[`` must
    come right after the last matched element (ignored modules skipped) and enters that
    branch; ``]`` returns to the enclosing axis after the branch.
    """
    n = word.ids.shape[0]
    ok = np.ones(cpos.shape, bool)
    axis, last = cpos, cpos
    stack: list[tuple[np.ndarray, np.ndarray]] = []     # (enclosing axis position, '[' position)
    for el in right:
        if el == "[":
            b = ctx.next_visible(last + 1)
            ok &= b < n
            b = np.where(ok, b, 0)
            ok &= word.ids[b] == ctx.push
            stack.append((axis, b))
            axis = last = b
        elif el == "]":
            axis, b = stack.pop()
            last = ctx.match[b]
        elif isinstance(el, CtxModule):
            nxt = ctx.right_neighbour(np.where(ok, axis, -1))
            ok &= _module_ok(word, nxt, el)
            _bind(binding, nxt, el.formals)
            axis = last = np.where(ok, nxt, 0)
    return ok


def _as_array(value: np.ndarray | float, n: int, dtype: type, what: str) -> np.ndarray:
    """Broadcast an expression result (scalar or (n,)) to a (n,) array of ``dtype``."""
    if isinstance(value, np.ndarray) and value.dtype == dtype and value.shape == (n,):
        return value
    arr = np.asarray(value)
    if arr.shape not in ((), (n,)):
        raise ValueError(f"{what} returned an array of shape {arr.shape}, expected ({n},) or a scalar")
    if dtype is bool and arr.dtype != bool:
        arr = arr != 0
    return np.broadcast_to(arr.astype(dtype, copy=False), (n,))


def _scalar_or_array(value: np.ndarray | float, n: int, what: str) -> np.ndarray | float:
    """An argument's value as a float or a float64 (n,) array (no broadcast copy)."""
    if isinstance(value, np.ndarray) and value.dtype == np.float64 and value.shape == (n,):
        return value
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape == ():
        return float(arr)
    if arr.shape != (n,):
        raise ValueError(f"{what} returned an array of shape {arr.shape}, expected ({n},) or a scalar")
    return arr


def _applicable(word: Word, plan: _Plan, k: int, cpos: np.ndarray,
                contexts: Callable[[], _Contexts]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Which candidates (positions (n,)) production ``k`` applies to, and its env over them.

    Returns local indices (m,) into ``cpos`` and the env (name -> float64 (m,)).
    """
    prod = plan.grammar.productions[k]
    ok = np.ones(cpos.shape, bool)
    binding: Binding = {}
    if prod.formals:
        ok &= word.nparams[cpos] == len(prod.formals)
        _bind(binding, cpos, prod.formals)
    if prod.left:
        ok &= _match_left(word, contexts(), cpos, prod.left, binding)
    if prod.right:
        ok &= _match_right(word, contexts(), cpos, prod.right, binding)
    keep = np.flatnonzero(ok)
    width = word.params.shape[1]
    env = {name: (word.params[:, col][at[keep]] if col < width else np.full(keep.size, np.nan))
           for name, (at, col) in binding.items()}
    if prod.guard is not None and keep.size:
        g = _as_array(prod.guard(env, keep.size), keep.size, bool, f"guard of production {k + 1}")
        keep = keep[g]
        env = {name: v[g] for name, v in env.items()}
    return keep, env


# ----------------------------------------------------------------------------------------------
# rule choice


Record = tuple[int, np.ndarray, dict[str, np.ndarray]]


def _choose(word: Word, plan: _Plan, pos: np.ndarray, prods: tuple[int, ...],
            rng: np.random.Generator, contexts: Callable[[], _Contexts]) -> list[Record]:
    """Choose the production for every instance ``pos`` (int (n,)) of one predecessor.

    The first applicable production in written order wins; when it carries a probability, the
    choice is weighted over all applicable productions that carry one.
    Returns (production, positions, env) records of the instances that get rewritten.
    """
    productions = plan.grammar.productions
    n = pos.size
    state = np.zeros(n, np.int8)          # 0 open, 1 chosen deterministically, 2 stochastic
    records: list[Record] = []
    stochastic: list[tuple[int, np.ndarray, dict[str, np.ndarray]]] = []
    for k in prods:
        prob = productions[k].prob
        open_ = np.flatnonzero(state == 0 if prob is None else state != 1)
        if not open_.size:
            continue
        keep, env = _applicable(word, plan, k, pos[open_], contexts)
        app = open_[keep]
        if prob is None:
            state[app] = 1
            records.append((k, pos[app], env))
        else:
            state[app] = 2
            stochastic.append((k, app, env))
    if stochastic:
        records += _weighted_choice(productions, pos, state, stochastic, rng)
    return records


def _weighted_choice(productions: tuple[Production, ...], pos: np.ndarray, state: np.ndarray,
                     stochastic: list[tuple[int, np.ndarray, dict[str, np.ndarray]]],
                     rng: np.random.Generator) -> list[Record]:
    """Draw one production per stochastic instance with weights ``prob`` (zero total: none)."""
    n = pos.size
    total = np.zeros(n)
    for k, app, _ in stochastic:
        total[app] += productions[k].prob
    st = np.flatnonzero(state == 2)
    u = np.zeros(n)
    u[st] = rng.random(st.size) * total[st]
    cum = np.zeros(n)
    pick = np.full(n, -1, np.int64)
    last = np.full(n, -1, np.int64)
    for k, app, _ in stochastic:
        cum[app] += productions[k].prob
        last[app] = k
        hit = app[(pick[app] < 0) & (u[app] < cum[app])]
        pick[hit] = k
    # rounding can leave u == total: the last applicable production takes it
    rest = (pick < 0) & (total > 0)
    pick[rest] = last[rest]
    out: list[Record] = []
    for k, app, env in stochastic:
        sel = pick[app] == k
        if sel.any():
            out.append((k, pos[app[sel]], {name: v[sel] for name, v in env.items()}))
    return out


# ----------------------------------------------------------------------------------------------
# one step


def _step_table(word: Word, table: _Table, max_modules: int) -> tuple[Word, int]:
    """DOL step by successor-table gather: no Python loop over modules.

    When most successors are about as long as the longest one, rows of a padded (n_ids, Lmax)
    table are gathered and compressed with a mask; otherwise a repeated start offset plus a
    running index addresses the flat table.
    """
    ids = word.ids
    lens = table.length[ids]
    total = int(lens.sum())
    if total > max_modules:
        raise GrowthLimit(total, max_modules)
    if ids.size * table.padded.shape[1] <= 3 * total:
        new_ids = np.take(table.padded, ids, axis=0)[np.take(table.mask, ids, axis=0)]
    else:
        base = np.take(table.start, ids)
        base += lens
        base -= np.cumsum(lens)             # table start minus output start of each module
        src = np.repeat(base, lens)
        del base
        src += np.arange(total)
        new_ids = np.take(table.flat, src)
        del src
    applied = int(np.count_nonzero(table.has_rule[ids]))
    return Word(new_ids, np.empty((total, 0)), np.zeros(total, np.int8)), applied


def _derive_by_expansion(word: Word, table: _Table, steps: int, max_modules: int,
                         on_step: Callable[[int, Word], None] | None,
                         progress: Callable[[int], None] | None = None) -> Word | None:
    """Pure DOL derivation by letter expansions E_i(a) = concat(E_{i-1}(b) for b in succ(a)).

    Every step is a handful of large block copies (one per successor module of each letter
    still present) instead of one gather per output module. Loops run over steps, letters and
    successor modules, never over the word. Returns None when the axiom is long or the
    expansions would need more than about three times the final word's memory.
    """
    axiom = word.ids
    if not 0 < axiom.size <= 1024 or steps == 0:
        return None
    n_ids = table.length.size
    succ = [table.flat[table.start[a]: table.start[a] + table.length[a]].tolist() for a in range(n_ids)]
    sizes = [[1] * n_ids]                            # exact Python ints: no overflow
    for i in range(1, steps + 1):
        prev = sizes[-1]
        sizes.append([sum(prev[b] for b in succ[a]) for a in range(n_ids)])
        total = sum(sizes[-1][c] for c in axiom.tolist())
        if total > max_modules:
            raise GrowthLimit(total, max_modules, step=i)
    # letters whose expansion is needed after each step, from the last step backward
    axiom_set = set(axiom.tolist())
    need = [axiom_set]
    for _ in range(steps):
        below = set().union(*(succ[a] for a in need[-1]))
        need.append(below | axiom_set if on_step is not None else below)
    need.reverse()
    final = sum(sizes[steps][c] for c in axiom.tolist())
    peak = max(sum(sizes[i][a] for a in need[i]) + sum(sizes[i - 1][a] for a in need[i - 1])
               for i in range(1, steps + 1))
    if peak > 3 * final + 100_000:
        return None
    exp = {a: np.array([a], np.int32) for a in need[0]}
    for i in range(1, steps + 1):
        exp = {a: (np.concatenate([exp[b] for b in succ[a]]) if succ[a] else np.zeros(0, np.int32))
               if table.has_rule[a] else np.array([a], np.int32) for a in need[i]}
        if on_step is not None or i == steps:
            ids = np.concatenate([exp[c] for c in axiom.tolist()])
            out = Word(ids, np.empty((ids.size, 0)), np.zeros(ids.size, np.int8))
            if on_step is not None:
                on_step(i, out)
        if progress is not None:
            progress(i)
    return out


def _pair_expansions(word: Word, pairs: list[tuple[int, int]], inverse: np.ndarray,
                     rule: dict[tuple[int, int], int], kids: list[list[tuple[int, int]]],
                     steps: int, n_out: int) -> tuple[np.ndarray, np.ndarray] | None:
    """Final ids and arities of a static derivation by letter expansions over (id, arity)
    pairs (as :func:`_derive_by_expansion`), or None for a long axiom or when the expansions
    would need more than about three times the final word's memory."""
    if word.ids.size > 1024:
        return None
    need = [set(pairs)]                              # pairs whose expansion is needed, by level
    for _ in range(steps):
        need.append({c for x in need[-1] if rule[x] >= 0 for c in kids[rule[x]]})
    need.reverse()                                   # need[i]: expansions by i steps
    size: dict[tuple[int, int], int] = dict.fromkeys(rule, 1)
    peak = 0
    for i in range(1, steps + 1):
        size = {x: 1 if rule[x] < 0 else sum(size[c] for c in kids[rule[x]]) for x in rule}
        peak = max(peak, sum(size[x] for x in need[i]))
    if peak > 3 * n_out + 100_000:
        return None
    single = {x: (np.array([x[0]], np.int32), np.array([x[1]], np.int8)) for x in rule}
    exp = {x: single[x] for x in need[0]}
    for i in range(1, steps + 1):
        exp = {x: single[x] if rule[x] < 0 else
               (np.concatenate([exp[c][0] for c in kids[rule[x]]]),
                np.concatenate([exp[c][1] for c in kids[rule[x]]])) for x in need[i]}
    order = [pairs[j] for j in inverse.tolist()]
    return (np.concatenate([exp[x][0] for x in order]),
            np.concatenate([exp[x][1] for x in order]))


def _derive_static(word: Word, plan: _Plan, steps: int, max_modules: int,
                   progress: Callable[[int], None] | None = None) -> Word | None:
    """Derivation of a context-free deterministic grammar without guards, written once.

    With no guard, probability or context, the production rewriting a module depends only on
    its (id, arity), so the length of every module's expansion after r more steps is a table
    over the few (id, arity) pairs.  Each created module's final position is then known when
    it is created: modules no production rewrites (and all those of the last step) are written
    straight into the final word; the others are carried to the next level with their
    parameters.  Levels are processed in word order and, within a level, production by
    production as :func:`_step_general` does, so successor arguments (including any that draw
    random numbers) are evaluated in the same order.  Returns None when the grammar does not
    qualify or a production can erase (then the stepwise path runs).
    """
    prods = plan.grammar.productions
    if steps < 1 or any(p.guard is not None or p.prob is not None or p.left or p.right
                        or not p.successor for p in prods):
        return None
    order = [k for _, ks in plan.groups for k in ks]
    by_pred: dict[int, list[int]] = {}
    for k in range(len(prods)):
        by_pred.setdefault(prods[k].pred, []).append(k)

    def rule_of(pair: tuple[int, int]) -> int:
        for k in by_pred.get(pair[0], ()):
            if not prods[k].formals or len(prods[k].formals) == pair[1]:
                return k
        return -1

    kids = [[(sm.id, len(sm.args)) for sm in p.successor] for p in prods]
    codes = word.ids.astype(np.int64) * 256 + word.nparams
    uniq, inverse = np.unique(codes, return_inverse=True)
    axiom_pairs = [(int(c) // 256, int(c) % 256) for c in uniq.tolist()]
    counts = np.bincount(inverse.reshape(-1), minlength=uniq.size).tolist()
    rule: dict[tuple[int, int], int] = {}
    frontier = set(axiom_pairs)
    while frontier:                                   # all (id, arity) pairs that can occur
        for x in frontier:
            rule[x] = rule_of(x)
        frontier = {c for x in frontier if rule[x] >= 0 for c in kids[rule[x]]} - rule.keys()
    sizes = [dict.fromkeys(rule, 1)]                  # exact Python ints
    for i in range(1, steps + 1):
        prev = sizes[-1]
        sizes.append({x: 1 if rule[x] < 0 else sum(prev[c] for c in kids[rule[x]]) for x in rule})
        total = sum(sizes[i][x] * n for x, n in zip(axiom_pairs, counts))
        if total > max_modules:
            raise GrowthLimit(total, max_modules, step=i)
    # parameter width as the last step sets it (see _step_general): the widest module it
    # copies, and every successor module of the productions it tries on some module
    reach, kept = set(axiom_pairs), set()
    for _ in range(steps - 1):
        kept |= {x for x in reach if rule[x] < 0}
        reach = {c for x in reach if rule[x] >= 0 for c in kids[rule[x]]}
    last = kept | reach                              # the pairs of the word before the last step
    width = max([x[1] for x in last if rule[x] < 0], default=0)
    for pred, ks in plan.groups:
        open_ = {x for x in last if x[0] == pred}
        for k in ks:
            if not open_:
                break
            width = max([width] + [a for _, a in kids[k]])
            formals = prods[k].formals
            open_ = {x for x in open_ if formals and len(formals) != x[1]}
    n_out = total
    # ids and arities do not depend on parameter values: letter expansions of the (id, arity)
    # pairs build them with block copies when that fits; otherwise they are written with the
    # parameters below
    built = _pair_expansions(word, axiom_pairs, inverse.reshape(-1), rule, kids, steps, n_out)
    ids, nps = built if built is not None else (np.empty(n_out, np.int32), np.empty(n_out, np.int8))
    columns = np.full((width, n_out), np.nan)        # parameters column by column
    # the axiom: positions from the expansion lengths, then its unrewritten modules
    lut = np.array([sizes[steps][x] for x in axiom_pairs], np.int64)
    pos = np.cumsum(lut[inverse.reshape(-1)])
    pos -= lut[inverse.reshape(-1)]
    k_of = np.array([rule[x] for x in axiom_pairs], np.int64)[inverse.reshape(-1)]
    keep = np.flatnonzero(k_of < 0)
    if built is None:
        ids[pos[keep]] = word.ids[keep]
        nps[pos[keep]] = word.nparams[keep]
    for c in range(min(width, word.params.shape[1])):
        columns[c][pos[keep]] = word.params[keep, c]
    level: dict[int, tuple[np.ndarray, list[np.ndarray]]] = {}    # positions, formal columns
    for k in order:
        sel = np.flatnonzero(k_of == k)
        if sel.size:
            level[k] = (pos[sel], [word.params[sel, c] for c in range(len(prods[k].formals))])
    del codes, inverse, pos, k_of, keep
    for t in range(steps):
        r = steps - t                                # this level is rewritten by step t + 1
        nxt: dict[int, list[tuple[np.ndarray, list[np.ndarray | float]]]] = {}
        for k in order:
            if k not in level:
                continue
            at, par = level[k]
            m = at.size
            prod = prods[k]
            env = dict(zip(prod.formals, par))
            below = sizes[r - 1]
            offset = 0
            for j, sm in enumerate(prod.successor):
                child = kids[k][j]
                dest = at + offset if offset else at
                offset += below[child]
                vals = [_scalar_or_array(arg(env, m), m,
                                         f"argument {c + 1} of module {j + 1} in production {k + 1}")
                        for c, arg in enumerate(sm.args)]
                kc = rule[child]
                if kc < 0 or r == 1:                 # final: write it in place
                    if built is None:
                        ids[dest] = sm.id
                        nps[dest] = len(sm.args)
                    for c, v in enumerate(vals):
                        columns[c][dest] = v
                else:                                # rewritten next: keep what its formals bind
                    nxt.setdefault(kc, []).append((dest, vals[: len(prods[kc].formals)]))
        level = {}
        for kc, parts in nxt.items():
            at = np.concatenate([p for p, _ in parts])
            par = [np.concatenate([np.broadcast_to(v[c], p.shape) for p, v in parts])
                   for c in range(len(prods[kc].formals))]
            if len(parts) > 1:                       # word order within the level
                o = np.argsort(at, kind="stable")
                at, par = at[o], [col[o] for col in par]
            level[kc] = (at, par)
        if progress is not None:
            progress(t + 1)
    return Word(ids, columns.T, nps)


def _step_general(word: Word, plan: _Plan, rng: np.random.Generator,
                  max_modules: int) -> tuple[Word, int]:
    """Parametric / contextual / stochastic step: vectorised per production."""
    ids, params, nparams = word.ids, word.params, word.nparams
    n = ids.shape[0]
    cache: list[_Contexts] = []

    def contexts() -> _Contexts:
        if not cache:
            cache.append(_Contexts(word, plan.grammar))
        return cache[0]

    records: list[Record] = []
    for pred, prods in plan.groups:
        pos = np.flatnonzero(ids == pred)
        if pos.size:
            records += _choose(word, plan, pos, prods, rng, contexts)
    productions = plan.grammar.productions
    lens = np.ones(n, np.int64)
    for k, at, _ in records:
        lens[at] = len(productions[k].successor)
    total = int(lens.sum())
    if total > max_modules:
        raise GrowthLimit(total, max_modules)
    rewritten = np.concatenate([at for _, at, _ in records]) if records else np.zeros(0, np.int64)
    # Every module is first repeated over its output block (streaming copies): identity modules
    # are then complete, and rewritten blocks start as (pred id, no parameters, NaN) to be
    # overwritten by the successor modules below.
    new_ids = np.repeat(ids, lens)
    src_np = nparams.copy()
    src_np[rewritten] = 0
    width = max([int(src_np.max(initial=0))]
                + [len(sm.args) for k, _, _ in records for sm in productions[k].successor])
    new_np = np.repeat(src_np, lens)
    del src_np
    # parameters column-major: (width, n) source rows repeated along axis 1, then transposed
    src = np.full((width, n), np.nan)
    cols = min(width, params.shape[1])
    src[:cols] = params[:, :cols].T
    src[:, rewritten] = np.nan
    columns = np.repeat(src, lens, axis=1)
    del src, rewritten
    offsets = np.cumsum(lens)
    offsets -= lens
    del lens
    for k, at, env in records:
        succ = productions[k].successor
        if not succ or not at.size:
            continue
        first = offsets[at]                                     # output block of each instance
        m = at.size
        for j, sm in enumerate(succ):
            d = first + j if j else first
            new_ids[d] = sm.id
            new_np[d] = len(sm.args)
            for c, arg in enumerate(sm.args):
                columns[c][d] = _scalar_or_array(
                    arg(env, m), m, f"argument {c + 1} of module {j + 1} in production {k + 1}")
    new_params = columns.T
    applied = sum(at.size for _, at, _ in records)
    return Word(new_ids, new_params, new_np), applied


def _step(word: Word, plan: _Plan, rng: np.random.Generator, max_modules: int) -> tuple[Word, int]:
    """One parallel step; returns the new word and how many modules a production rewrote."""
    if plan.table is not None and word.params.shape[1] == 0:
        return _step_table(word, plan.table, max_modules)
    return _step_general(word, plan, rng, max_modules)


def _check_limit(max_modules: int) -> None:
    if int(max_modules) != max_modules or max_modules < 0:
        raise ValueError(f"max_modules must be a non-negative integer, got {max_modules!r}")


def derive_step(word: Word, grammar: Grammar, rng: np.random.Generator, *, max_modules: int) -> Word:
    """One parallel rewriting step of ``word`` by ``grammar``.

    Parameters
    ----------
    word : Word
        N modules.
    grammar : Grammar
        Productions; modules without an applicable production are copied.
    rng : numpy.random.Generator
        Source of the stochastic rule choices.
    max_modules : int
        Largest allowed length of the new word.

    Returns
    -------
    Word
        The rewritten word (length = sum of the chosen successor lengths).

    Raises
    ------
    GrowthLimit
        Before allocating, when the exact new length exceeds ``max_modules``.
    ValueError
        On an invalid grammar or word.
    """
    _check_limit(max_modules)
    plan = _compile(grammar)
    check_word(word, plan.n_ids)
    return _step(word, plan, rng, int(max_modules))[0]


def _same(a: Word, b: Word) -> bool:
    return (a.ids.shape == b.ids.shape and np.array_equal(a.ids, b.ids)
            and np.array_equal(a.nparams, b.nparams) and a.params.shape == b.params.shape
            and np.array_equal(a.params, b.params, equal_nan=True))


def _decompose(word: Word, plan: _Plan, rng: np.random.Generator, max_modules: int) -> Word:
    """Apply decomposition rules until the word no longer changes (at most 16 rounds)."""
    for rounds in range(MAX_DECOMPOSE_ROUNDS + 1):
        new, applied = _step(word, plan, rng, max_modules)
        if applied == 0 or _same(new, word):
            return word
        if rounds == MAX_DECOMPOSE_ROUNDS:
            break
        word = new
    raise ValueError(f"decomposition did not terminate after {MAX_DECOMPOSE_ROUNDS} rounds")


def expected_lengths(word: Word, grammar: Grammar, steps: int, *,
                     stop_above: float = math.inf) -> np.ndarray | None:
    """The expected word length after each of ``steps`` steps from ``word`` (index 0 is the
    axiom's length), cheaply and before deriving anything; None when the growth cannot be
    predicted (a guard, a context, or formals whose arity some module does not carry).

    Deterministic productions give the exact lengths; stochastic ones the expectation (each
    successor weighted by its probability).  Stops after the first length past ``stop_above``
    (the returned array is then shorter than ``steps + 1``).
    """
    plan = _compile(grammar)
    n_ids = plan.n_ids
    prods = grammar.productions
    arity: dict[int, set[int]] = {}
    if len(word):
        for i, k in zip(word.ids.tolist(), word.nparams.tolist()):
            arity.setdefault(i, set()).add(k)
    for prod in prods:
        for sm in prod.successor:
            arity.setdefault(sm.id, set()).add(len(sm.args))
    growth = np.eye(n_ids)
    for pred, group in plan.groups:
        rows = [prods[k] for k in group]
        if any(r.guard is not None or r.left is not None or r.right is not None for r in rows):
            return None
        if any(r.formals and arity.get(pred, {len(r.formals)}) != {len(r.formals)}
               for r in rows):
            return None
        row = np.zeros(n_ids)
        if rows[0].prob is None:                    # the first applies to every instance
            for sm in rows[0].successor:
                row[sm.id] += 1.0
        else:
            weights = [r.prob or 0.0 for r in rows if r.prob is not None]
            total = float(sum(weights))
            if total <= 0.0:
                continue                            # no choice: copied unchanged
            for r in rows:
                if r.prob is not None:
                    for sm in r.successor:
                        row[sm.id] += r.prob / total
        growth[pred] = row
    counts = np.bincount(word.ids, minlength=n_ids).astype(np.float64) if len(word) else \
        np.zeros(n_ids)
    out = [float(counts.sum())]
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(int(steps)):
            if out[-1] > stop_above:
                break
            counts = counts @ growth
            out.append(float(counts.sum()))
    return np.asarray(out)


def derive(word: Word, grammar: Grammar, steps: int, rng: np.random.Generator, *,
           max_modules: int = 20_000_000,
           on_step: Callable[[int, Word], None] | None = None,
           decompose: Grammar | None = None,
           queries: Callable[[Word], Word] | None = None,
           progress: Callable[[int], None] | None = None) -> Word:
    """Derive ``steps`` parallel steps from the axiom ``word``.

    Parameters
    ----------
    word : Word
        The axiom, N modules.
    grammar : Grammar
        Productions.
    steps : int
        Number of derivation steps (>= 0).
    rng : numpy.random.Generator
        Source of the stochastic rule choices.
    max_modules : int
        Limit on every intermediate word; :class:`GrowthLimit` names the step and size.
    on_step : callable ``(i, word)``, optional
        Called after step i (1-based) is complete (decomposed, queries filled).
    decompose : Grammar, optional
        Rules applied after each step until the word no longer changes (at most 16 rounds).
    queries : callable ``word -> word``, optional
        Fills query modules (?P, ?H); called on the axiom and after every step.
    progress : callable ``(i)``, optional
        Called after step i (1-based) with no word: unlike ``on_step`` it lets a context-free
        grammar without guards or probabilities be derived straight into the final word.

    Returns
    -------
    Word
    """
    _check_limit(max_modules)
    if int(steps) != steps or steps < 0:
        raise ValueError(f"iterations must be a non-negative integer, got {steps!r}")
    plan = _compile(grammar)
    dplan = _compile(decompose) if decompose is not None else None
    check_word(word, plan.n_ids)
    if len(word) > max_modules:
        raise GrowthLimit(len(word), max_modules, step=0)
    if plan.table is not None and dplan is None and queries is None and word.params.shape[1] == 0:
        done = _derive_by_expansion(word, plan.table, int(steps), int(max_modules), on_step,
                                    progress)
        if done is not None:
            return done
    if dplan is None and queries is None and on_step is None:
        done = _derive_static(word, plan, int(steps), int(max_modules), progress)
        if done is not None:
            return done
    if queries is not None:
        word = queries(word)
    for i in range(1, int(steps) + 1):
        try:
            word, _ = _step(word, plan, rng, int(max_modules))
            if dplan is not None:
                word = _decompose(word, dplan, rng, int(max_modules))
        except GrowthLimit as exc:
            raise GrowthLimit(exc.predicted, exc.limit, step=i) from None
        if queries is not None:
            word = queries(word)
        if on_step is not None:
            on_step(i, word)
        if progress is not None:
            progress(i)
    return word
