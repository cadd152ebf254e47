#!/usr/bin/env python3
"""Count the library's public items (docs/architecture.md, "The public API").

The rule: the lines that declare `pub fn|struct|enum|trait|type|const|static|mod|use`
(not `pub(crate)` or `pub(super)`; methods included, fields not), outside
`#[cfg(test)]` modules and private inline modules, of the files reachable from `src/lib.rs` through `pub mod`
alone, every feature on (a `#[cfg(feature = ...)]` on a `pub mod` is ignored).

    python3 .ci/public_items.py [SRC]        # SRC defaults to src/
    python3 .ci/public_items.py --files      # also one line per file

Prints `N public items in M public files`. Standard library only.
"""

import re
import sys
from pathlib import Path

ITEM = re.compile(
    r"^\s*pub\s+(?:(?:unsafe|async|const|extern\s+\"[^\"]*\")\s+)*"
    r"(fn|struct|enum|trait|type|const|static|mod|use)\b"
)
PUB_MOD = re.compile(r"^\s*pub\s+mod\s+([A-Za-z_][A-Za-z0-9_]*)\s*;")
ANY_MOD = re.compile(r"^\s*(?:pub(?:\([^)]*\))?\s+)?mod\s+[A-Za-z_][A-Za-z0-9_]*\s*\{")
PRIVATE_MOD = re.compile(r"^\s*(?:pub\([^)]*\)\s+)?mod\s+[A-Za-z_][A-Za-z0-9_]*\s*\{")


def code_lines(text):
    """The file's lines with every `#[cfg(test)] mod NAME { ... }` block and every
    inline module that is not `pub` (`mod shaping { ... }`) left out (found by
    brace depth)."""
    lines = text.splitlines()
    out, i = [], 0
    while i < len(lines):
        line = lines[i]
        test = line.strip() == "#[cfg(test)]" and i + 1 < len(lines) and ANY_MOD.match(lines[i + 1])
        if test or PRIVATE_MOD.match(line):
            depth, i = 0, i + 1 if test else i
            while i < len(lines):
                depth += lines[i].count("{") - lines[i].count("}")
                i += 1
                if depth <= 0:
                    break
            continue
        out.append(line)
        i += 1
    return out


def module_file(directory, name):
    for candidate in (directory / f"{name}.rs", directory / name / "mod.rs"):
        if candidate.is_file():
            return candidate
    return None


def children_dir(path):
    """Where the submodules of the module in `path` live."""
    if path.name in ("mod.rs", "lib.rs"):
        return path.parent
    return path.parent / path.stem


def main(argv):
    src = Path(next((a for a in argv if not a.startswith("--")), "src"))
    per_file = "--files" in argv
    todo, seen, counts = [src / "lib.rs"], set(), {}
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        lines = code_lines(path.read_text(encoding="utf-8"))
        counts[path] = sum(1 for line in lines if ITEM.match(line))
        for line in lines:
            m = PUB_MOD.match(line)
            if m:
                child = module_file(children_dir(path), m.group(1))
                if child is None:
                    sys.exit(f"{path}: pub mod {m.group(1)} has no file")
                todo.append(child)
    if per_file:
        for path in sorted(counts):
            print(f"{counts[path]:5} {path.relative_to(src)}")
    # lib.rs counts its items but is not itself one of the "public files".
    files = len(counts) - 1
    print(f"{sum(counts.values())} public items in {files} public files")


if __name__ == "__main__":
    main(sys.argv[1:])
