#!/usr/bin/env python3
"""Fails (exit 1) if the modules of the kinserve library import each other in a cycle.

Usage: python3 tools/check_cycles.py [SRC_DIR]   (default: the src/ next to tools/)
       add -v to print every edge of the graph.

Python 3, standard library only. It reads every ``src/**/*.rs`` (not ``src/main.rs``,
the binary's root: its ``crate::`` is the binary, and it reaches the library as
``kinserve::``) and builds a graph of modules:

Nodes
  One per file: ``src/lib.rs`` is the root (``crate``), ``src/foo.rs`` and
  ``src/foo/mod.rs`` are ``foo``, ``src/foo/bar.rs`` is ``foo::bar``. Inline modules
  (``mod tests { ... }``) belong to the file they are written in (their ``super::``
  is resolved correctly, then mapped back to the file).

Edges
  From comment- and string-free code (doc links such as [`super::fk`] are not
  dependencies):
  * every path of a ``use`` tree (``use crate::a::{b::C, d}``, ``pub use``,
    ``use super::x``, ``use self::x``, ``use child::x`` where ``child`` is a module
    declared here with ``mod child;``);
  * every other path starting with ``crate::``, ``super::``, ``self::`` or a declared
    child module (``crate::algo::jacobi::svd(&a)``).
  A path goes to the longest prefix of it that is a module (``crate::algo::fk::PoseL``
  -> ``algo::fk``; ``crate::Workspace`` -> the root). When the next segment is a name
  that module imports or re-exports (``crate::Workspace`` is lib.rs's
  ``pub use workspace::Workspace``; ``crate::algo::lanes`` may be a re-exported
  module), the edge follows the import to the module that defines it, so a facade
  never hides a cycle behind it. ``mod x;`` declarations are not edges.

The rule for nesting
  An edge from a module to itself or to one of its own ancestors (a child using
  ``super::Item`` defined in its parent's file, anything reaching the root's items
  that are not re-exports) is dropped: a parent and its children sharing items is
  how Rust modules are built (the parent declares them, re-exports them, holds what
  they share), not a cycle. An edge from a parent to its child (``pub use
  child::X``, ``child::f()``) is kept, as is every edge between modules neither of
  which contains the other. So a cycle is reported only when two files that are
  not each other's ancestor, e.g. the sibling files ``algo/jacobi.rs`` and
  ``algo/linalg.rs``, or ``workspace.rs`` and ``algo/fk.rs``, reach each other,
  directly or through others. ``#[cfg(test)]`` code counts like any other code
  (it is compiled into the same modules).

Output: every strongly connected component of more than one module, each with one
cycle and the file:line of every edge on it; exit 1 if there is any, else a one-line
summary and exit 0. Limits: macros are not expanded, and ``#[path]`` attributes and
``include!`` are not followed (kinserve uses neither).
"""

import os
import re
import sys


def strip(text):
    """Replaces comments, string and char literals by spaces (newlines kept)."""
    out = []
    i, n = 0, len(text)

    def blank(s):
        return re.sub(r"[^\n]", " ", s)

    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(blank(text[i:j]))
            i = j
        elif text.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if text.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            out.append(blank(text[i:j]))
            i = j
        else:
            m = re.compile(r'b?r(#*)"').match(text, i)
            if m and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
                end = text.find('"' + m.group(1), m.end())
                j = n if end < 0 else end + 1 + len(m.group(1))
                out.append(blank(text[i:j]))
                i = j
                continue
            if c == '"' or (c == "b" and text.startswith('b"', i)):
                j = i + (2 if c == "b" else 1)
                while j < n and text[j] != '"':
                    j += 2 if text[j] == "\\" else 1
                out.append(blank(text[i : j + 1]))
                i = j + 1
                continue
            if c == "'":
                m = re.compile(r"'(?:\\u\{[0-9a-fA-F]+\}|\\x[0-9a-fA-F]{2}|\\.|[^\\'\n])'").match(text, i)
                if m:
                    out.append(blank(m.group(0)))
                    i = m.end()
                    continue
            out.append(c)
            i += 1
    return "".join(out)


TOKEN = re.compile(r"r#\w+|[A-Za-z_]\w*|::|[{}();,*]|\S")


def tokens(code):
    """(token, line) pairs."""
    line_starts = [0] + [m.end() for m in re.finditer("\n", code)]
    out = []
    li = 0
    for m in TOKEN.finditer(code):
        while li + 1 < len(line_starts) and line_starts[li + 1] <= m.start():
            li += 1
        t = m.group(0)
        out.append((t[2:] if t.startswith("r#") else t, li + 1))
    return out


def parse_use_tree(toks, i, prefix, acc):
    """Parses a use tree at toks[i]; appends (segments, alias) to acc; returns the index after it."""
    segs = list(prefix)
    while i < len(toks):
        t = toks[i][0]
        if t == "{":
            i += 1
            while i < len(toks) and toks[i][0] != "}":
                i = parse_use_tree(toks, i, segs, acc)
                if i < len(toks) and toks[i][0] == ",":
                    i += 1
            return i + 1
        if t == "*":
            acc.append((segs + ["*"], None))
            return i + 1
        if re.fullmatch(r"[A-Za-z_]\w*", t):
            segs.append(t)
            i += 1
            if i < len(toks) and toks[i][0] == "::":
                i += 1
                continue
            alias = None
            if i + 1 < len(toks) and toks[i][0] == "as":
                alias = toks[i + 1][0]
                i += 2
            if segs[-1] == "self" and len(segs) > 1 and len(segs) > len(prefix):
                segs = segs[:-1]
            acc.append((segs, alias))
            return i
        if t == "::":  # leading `::` (extern path)
            i += 1
            continue
        return i
    return i


class Module:
    def __init__(self, path, name):
        self.path = path
        self.name = name  # tuple of segments; () is the root
        self.children = set()  # child modules declared with `mod x;` (and inline ones)
        self.refs = []  # (scope, segments, line): paths used, scope = inline module path
        self.imports = {}  # (scope, name) -> (scope, segments): what `use` brought in


def module_name(rel):
    parts = rel[:-3].split(os.sep)
    if parts == ["lib"]:
        return ()
    if parts[-1] == "mod":
        parts = parts[:-1]
    return tuple(parts)


def scan(mod, text):
    toks = tokens(strip(text))
    depth = 0
    inline = []  # (name, depth at which its body is)
    i = 0
    while i < len(toks):
        t, line = toks[i]
        scope = mod.name + tuple(name for name, _ in inline)
        if t == "{":
            depth += 1
            i += 1
        elif t == "}":
            if inline and inline[-1][1] == depth:
                inline.pop()
            depth -= 1
            i += 1
        elif t == "mod" and i + 2 < len(toks) and re.fullmatch(r"\w+", toks[i + 1][0]):
            name, nxt = toks[i + 1][0], toks[i + 2][0]
            if nxt == ";":
                mod.children.add(scope + (name,))
                i += 3
            elif nxt == "{":
                mod.children.add(scope + (name,))
                depth += 1
                inline.append((name, depth))
                i += 3
            else:
                i += 1
        elif t == "use" and (i == 0 or toks[i - 1][0] != "::"):
            acc = []
            j = parse_use_tree(toks, i + 1, [], acc)
            for segs, alias in acc:
                mod.refs.append((scope, segs, line))
                last = alias or segs[-1]
                if last not in ("*", "self", "_"):
                    mod.imports[(scope, last)] = (scope, segs)
            while j < len(toks) and toks[j][0] != ";":
                j += 1
            i = j + 1
        elif re.fullmatch(r"[A-Za-z_]\w*", t) and i + 2 < len(toks) and toks[i + 1][0] == "::":
            if i > 0 and toks[i - 1][0] == "::":
                i += 1
                continue
            segs = [t]
            j = i + 1
            while j + 1 < len(toks) and toks[j][0] == "::" and re.fullmatch(r"[A-Za-z_]\w*", toks[j + 1][0]):
                segs.append(toks[j + 1][0])
                j += 2
            if segs[0] in ("crate", "super", "self") or scope + (segs[0],) in mod.children:
                mod.refs.append((scope, segs, line))
            i = j
        else:
            i += 1


def absolute(scope, segs, children):
    """The absolute segments of a path written in `scope`, or None (extern/local)."""
    s = list(segs)
    if s[0] == "crate":
        return s[1:]
    if s[0] in ("super", "self"):
        base = list(scope)
        while s and s[0] in ("super", "self"):
            if s[0] == "super":
                if not base:
                    return None
                base.pop()
            s = s[1:]
        return base + s
    if tuple(scope) + (s[0],) in children:
        return list(scope) + s
    return None


def resolve(modules, inline_owner, abs_segs, depth=0):
    """The file module (tuple) a path reaches, following imports and re-exports."""
    # Longest prefix that is a module (file or inline).
    k = len(abs_segs)
    while k > 0 and tuple(abs_segs[:k]) not in inline_owner:
        k -= 1
    target = tuple(abs_segs[:k])
    owner = modules[inline_owner[target]]
    rest = abs_segs[k:]
    if rest and depth < 16:
        imp = owner.imports.get((target, rest[0]))
        if imp:
            iscope, isegs = imp
            a = absolute(iscope, isegs, all_children(modules))
            if a is not None:
                return resolve(modules, inline_owner, a + rest[1:], depth + 1)
    return inline_owner[target]


_children_cache = {}


def all_children(modules):
    key = id(modules)
    if key not in _children_cache:
        s = set()
        for m in modules.values():
            s |= m.children
        _children_cache[key] = s
    return _children_cache[key]


def is_ancestor(a, b):
    """Whether module a contains module b (or is b)."""
    return b[: len(a)] == a


def fmt(name):
    return "::".join(name) if name else "crate"


def sccs(nodes, edges):
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]
    sys.setrecursionlimit(10000)

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, {})):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            out.append(comp)

    for v in sorted(nodes):
        if v not in index:
            visit(v)
    return out


def a_cycle(comp, edges):
    """One cycle through the component's first module (BFS back to it)."""
    members = set(comp)
    start = min(comp)
    prev = {start: None}
    queue = [start]
    while queue:
        v = queue.pop(0)
        for w in sorted(edges.get(v, {})):
            if w not in members:
                continue
            if w == start:
                path = [v]
                while prev[path[-1]] is not None:
                    path.append(prev[path[-1]])
                path.reverse()
                return path + [start]
            if w not in prev:
                prev[w] = v
                queue.append(w)
    return [start]


def main(argv):
    verbose = "-v" in argv
    args = [a for a in argv if a != "-v"]
    src = args[0] if args else os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src")
    src = os.path.normpath(src)
    modules = {}
    for root, _, files in os.walk(src):
        for f in sorted(files):
            if not f.endswith(".rs"):
                continue
            path = os.path.join(root, f)
            rel = os.path.relpath(path, src)
            if rel == "main.rs":
                continue
            name = module_name(rel)
            modules[name] = Module(os.path.relpath(path, os.path.dirname(src)), name)
    for mod in modules.values():
        with open(os.path.join(os.path.dirname(src), mod.path), encoding="utf-8") as fh:
            scan(mod, fh.read())
    # Every module path (file or inline) -> the file module holding it.
    inline_owner = {name: name for name in modules}
    for mod in modules.values():
        for child in mod.children:
            if child not in modules:
                inline_owner[child] = mod.name
    children = all_children(modules)

    edges = {}  # from -> {to: [(path, line)]}
    for mod in modules.values():
        for scope, segs, line in mod.refs:
            a = absolute(scope, segs, children)
            if a is None:
                continue
            a = [s for s in a if s != "*"]
            to = resolve(modules, inline_owner, a)
            if is_ancestor(to, mod.name):
                continue  # itself or one of its ancestors: the nesting rule
            edges.setdefault(mod.name, {}).setdefault(to, []).append((mod.path, line))

    if verbose:
        for a in sorted(edges):
            for b in sorted(edges[a]):
                where = ", ".join(f"{p}:{ln}" for p, ln in edges[a][b][:3])
                print(f"{fmt(a)} -> {fmt(b)}  ({where})")

    cyclic = [sorted(c) for c in sccs(modules.keys(), edges) if len(c) > 1]
    n_edges = sum(len(v) for v in edges.values())
    if not cyclic:
        print(f"check_cycles: no import cycle among {len(modules)} modules ({n_edges} edges)")
        return 0
    for comp in sorted(cyclic):
        print(f"import cycle among {len(comp)} modules: {', '.join(fmt(m) for m in comp)}")
        cyc = a_cycle(comp, edges)
        for a, b in zip(cyc, cyc[1:]):
            where = ", ".join(f"{p}:{ln}" for p, ln in edges[a][b][:3])
            print(f"    {fmt(a)} -> {fmt(b)}  ({where})")
    print(f"check_cycles: {len(cyclic)} cycle(s) among {len(modules)} modules")
    return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
