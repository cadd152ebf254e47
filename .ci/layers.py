#!/usr/bin/env python3
"""The library's layers, checked: no module imports from a layer above its own, and no
import cycle between modules.

Every `crate::PATH` (and `super::PATH`) in src/, outside src/cli/, src/main.rs and src/lib.rs
(which sit on top of everything), is a dependency of the file's unit on the unit PATH names.
A unit is a top-level module (`src/NAME.rs` or `src/NAME/`), or a submodule listed below by
its path (`release::schema`: src/release/schema.rs), which then counts apart from its parent.
The check fails, naming the file and line, on:

  - an upward import: a unit using a unit of a layer above its own;
  - an import cycle between units (of the same layer: across layers the first rule holds);
  - a unit in no layer (a new module is placed in the table on purpose).

    python3 .ci/layers.py            # check (exit 1 on a failure)
    python3 .ci/layers.py --graph    # also print every unit's dependencies

Comments and `#[cfg(test)]` modules are skipped; `use` lines, paths in code and `pub use` re-exports all count. The
table is described in docs/architecture.md ("Layers"): keep the two in step.
"""

import os
import re
import sys

# Bottom first. A unit may use units of its own layer and of the layers before it.
LAYERS = [
    ("vocabulary", ["vocab", "vocab::untrusted", "vocab::names", "vocab::numeric", "vocab::pose", "vocab::camera", "vocab::progress", "vocab::greedy"]),
    ("errors", ["error::hint", "error"]),
    ("model", ["sample"]),
    ("geometry", ["pnp"]),
    (
        "reading",
        [
            "release::limits", "release::image_io", "release::listing", "release::beneath", "release::source", "release::npz", "release::schema", "release::annotation",
            "release::csv_text", "release::metadata", "release::layout", "release::link", "release",
        ],
    ),
    ("writing", ["output"]),
    ("render", ["render"]),
    (
        "commands",
        ["commands", "commands::manifest", "commands::rederive", "commands::verify", "commands::stats", "commands::eval", "commands::diff", "commands::export", "commands::inspect"],
    ),
    ("figures", ["figures", "figures::plot", "figures::overlay", "figures::text", "figures::show"]),
    ("tools", ["review"]),
    ("synthetic", ["synth"]),
]

# Items the crate root re-exports (`crate::Error`, `crate::Split`): the unit that owns each.
ROOT_ITEMS = {
    "Error": "error",
    "Result": "error",
    "Camera": "vocab::camera",
    "Axis": "vocab::pose",
    "EulerAngles": "vocab::pose",
    "Annotation": "sample",
    "BBox": "sample",
    "Sample": "sample",
    "Split": "sample",
}

SKIP = ("src/cli/", "src/main.rs", "src/lib.rs")

IDENT = r"[A-Za-z_][A-Za-z0-9_]*"
# A path not followed by a braced group (possessive: `crate::a::{…}` is a GROUP, not `crate::a`).
PATH = re.compile(rf"(?<![A-Za-z0-9_$])(crate|super)((?:::{IDENT})++)(?!::\{{)")
# `use crate::{a::X, b}`, `use crate::release::{schema::{self, S}, npz}`: a braced group
# (nested ones included) names several units.
GROUP = re.compile(rf"(?<![A-Za-z0-9_$])(crate|super)((?:::{IDENT})*)::\{{")
TOKEN = re.compile(rf"\s*({IDENT}|::|[{{}},*])")
# A unit's own tests may compare it with another unit: `#[cfg(test)] mod NAME { … }` is skipped.
TESTS = re.compile(r"#\[cfg\(test\)\]\s*mod\s+\w+\s*\{")


def blank_tests(text):
    """`text` with the bodies of its `#[cfg(test)]` modules blanked (lines kept)."""
    out, pos = [], 0
    for m in TESTS.finditer(text):
        if m.start() < pos:
            continue
        depth, i = 0, m.end() - 1
        while i < len(text):
            depth += {"{": 1, "}": -1}.get(text[i], 0)
            if depth == 0:
                break
            i += 1
        out.append(text[pos : m.end()])
        out.append(re.sub(r"[^\n]", " ", text[m.end() : i]))
        pos = i
    out.append(text[pos:])
    return "".join(out)


def strip_comment(line):
    """The line without its `//` comment (string literals respected)."""
    in_str, i = False, 0
    while i < len(line):
        c = line[i]
        if c == "\\" and in_str:
            i += 2
            continue
        if c == '"':
            in_str = not in_str
        elif not in_str and line.startswith("//", i):
            return line[:i]
        i += 1
    return line


def group_paths(text, start):
    """Every path (list of segments) of the braced group opening at `start`, nested groups
    flattened; `self`, `*` and `as NAME` dropped (`a::{self, b}` gives `a` and `a::b`)."""
    tokens, pos = [], start
    depth = 0
    while pos < len(text):
        m = TOKEN.match(text, pos)
        if not m:
            break
        tok, pos = m.group(1), m.end()
        tokens.append(tok)
        depth += {"{": 1, "}": -1}.get(tok, 0)
        if depth == 0:
            break

    def tree(i, segs):
        out = []
        while i < len(tokens):
            tok = tokens[i]
            if tok == "{":
                i += 1
                while i < len(tokens) and tokens[i] != "}":
                    if tokens[i] == ",":
                        i += 1
                        continue
                    sub, i = tree(i, list(segs))
                    out += sub
                return out, i + 1
            if tok == "*":
                return [segs], i + 1
            if tok in ("}", ","):
                return [segs], i
            if tok == "as":
                return [segs], i + 2
            if tok != "self":
                segs = segs + [tok]
            i += 1
            if i < len(tokens) and tokens[i] == "::":
                i += 1
                continue
        return [segs], i

    return tree(0, [])[0]


class Units:
    def __init__(self):
        self.layer_of, self.layer_name = {}, []
        for rank, (name, units) in enumerate(LAYERS):
            self.layer_name.append(name)
            for u in units:
                self.layer_of[u] = rank

    def of_segments(self, segments):
        """The unit a module path (`["render", "plot", "Figure"]`) lies in."""
        if not segments:
            return None
        if len(segments) >= 2 and f"{segments[0]}::{segments[1]}" in self.layer_of:
            return f"{segments[0]}::{segments[1]}"
        return ROOT_ITEMS.get(segments[0], segments[0])

    def of_file(self, path):
        rel = os.path.relpath(path, "src").split(os.sep)
        mods = [p[:-3] if p.endswith(".rs") else p for p in rel]
        if mods[-1] == "mod":
            mods.pop()
        return mods, self.of_segments(mods)


def tarjan(edges):
    """Strongly connected components with more than one unit."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges.get(v, {}):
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
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def main():
    os.chdir(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    units = Units()
    failures, edges = [], {}
    for root, dirs, files in os.walk("src"):
        dirs.sort()
        for f in sorted(files):
            path = os.path.join(root, f)
            if not f.endswith(".rs") or path.startswith(SKIP):
                continue
            mods, unit = units.of_file(path)
            if unit not in units.layer_of:
                failures.append(f"{path}: unit `{unit}` is in no layer of .ci/layers.py")
                continue
            with open(path, encoding="utf-8") as fh:
                lines = [strip_comment(l) for l in fh.read().split("\n")]
            starts, text = [], ""
            for l in lines:
                starts.append(len(text))
                text += l + "\n"
            text = blank_tests(text)

            def line_no(pos):
                lo, hi = 0, len(starts) - 1
                while lo < hi:
                    mid = (lo + hi + 1) // 2
                    if starts[mid] <= pos:
                        lo = mid
                    else:
                        hi = mid - 1
                return lo + 1

            uses = []
            for m in PATH.finditer(text):
                segs = m.group(2).split("::")[1:]
                if m.group(1) == "super":
                    # `super::x` in src/a/b.rs (module a::b) is a::x; in a top-level
                    # module's own files it is (an inline module of) that module.
                    if len(mods) < 2:
                        continue
                    segs = mods[:-1] + segs
                uses.append((m.start(), units.of_segments(segs)))
            for m in GROUP.finditer(text):
                prefix = m.group(2).split("::")[1:]
                if m.group(1) == "super":
                    if len(mods) < 2:
                        continue
                    prefix = mods[:-1] + prefix
                for segs in group_paths(text, m.end() - 1):
                    uses.append((m.start(), units.of_segments(prefix + segs)))
            for pos, target in uses:
                if target is None or target == unit:
                    continue
                where = f"{path}:{line_no(pos)}"
                if target not in units.layer_of:
                    failures.append(f"{where}: `{target}` is in no layer of .ci/layers.py")
                    continue
                edges.setdefault(unit, {}).setdefault(target, where)
                lu, lt = units.layer_of[unit], units.layer_of[target]
                if lt > lu:
                    failures.append(
                        f"{where}: `{unit}` ({units.layer_name[lu]}) uses `{target}` "
                        f"({units.layer_name[lt]}), a layer above it"
                    )

    rank = lambda u: (units.layer_of.get(u, 99), u)
    if "--graph" in sys.argv:
        for u in sorted(edges, key=rank):
            deps = ", ".join(sorted(edges[u], key=rank))
            print(f"{units.layer_name[units.layer_of[u]]:>10}  {u}: {deps}")
    for comp in tarjan(edges):
        inside = [
            f"    {edges[a][b]}: `{a}` uses `{b}`"
            for a in sorted(comp, key=rank)
            for b in sorted(edges.get(a, {}), key=rank)
            if b in comp
        ]
        failures.append(f"import cycle between {', '.join(comp)}:\n" + "\n".join(inside))

    if failures:
        print("\n".join(failures))
        print(f"layers: {len(failures)} failure(s); the layers are in docs/architecture.md")
        return 1
    print(f"layers: {len(edges)} units in {len(LAYERS)} layers, no upward import, no cycle")
    return 0


if __name__ == "__main__":
    sys.exit(main())
