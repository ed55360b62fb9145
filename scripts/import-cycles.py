#!/usr/bin/env python3
"""Import circles between the modules of each crate: prints them and exits
non-zero if there is one (CI runs it).

A module's imports are the paths it names (`use` or inline) that start with
`crate::`, `super::` or `self::` (or, in a `mod.rs`/`lib.rs`, a child's
name), resolved to the deepest module file they reach. Edges to a module's
own ancestors or descendants are left out: a parent re-exporting its
children and a child using its parent's items is how Rust modules nest,
not a circle. What remains are imports between siblings and cousins, and a
cycle among those is a layering a maintainer has to untangle.

    python3 scripts/import-cycles.py [CRATE_DIR ...]   (default: the workspace's crates)
"""
import re
import sys
from pathlib import Path

CRATES = ["radarloc-core", "radarloc-golden", "radarloc-host", "radarloc-capi", "radarloc-fuzz", "tests"]


def module_of(src: Path, f: Path) -> tuple:
    rel = f.relative_to(src).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] in ("mod", "lib", "main"):
        parts = parts[:-1]
    return tuple(parts)


def strip_comments(text: str) -> str:
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return "\n".join(line.split("//")[0] for line in text.splitlines())


def strip_tests(text: str) -> str:
    # `#[cfg(test)] mod tests { ... }` blocks: tests may reach anywhere.
    out, i = [], 0
    for m in re.finditer(r"#\[cfg\(test\)\]\s*mod\s+\w+\s*\{", text):
        if m.start() < i:
            continue
        out.append(text[i:m.start()])
        depth, j = 1, m.end()
        while j < len(text) and depth:
            depth += {"{": 1, "}": -1}.get(text[j], 0)
            j += 1
        i = j
    out.append(text[i:])
    return "".join(out)


def crate_graph(src: Path):
    files = {module_of(src, f): f for f in src.rglob("*.rs")}
    mods = set(files)
    edges = {m: set() for m in mods}
    for m, f in files.items():
        text = strip_tests(strip_comments(f.read_text()))
        is_dir_mod = f.name in ("mod.rs", "lib.rs", "main.rs")
        here = m  # the module the file is
        for path in re.findall(r"\b((?:crate|super|self)(?:::\w+)+)", text):
            segs = path.split("::")
            base = list(here)
            while segs and segs[0] in ("crate", "super", "self"):
                head = segs.pop(0)
                if head == "crate":
                    base = []
                elif head == "super":
                    base = base[:-1]
            target = tuple(base)
            for s in segs:
                if target + (s,) in mods:
                    target = target + (s,)
                else:
                    break
            if target in mods:
                edges[m].add(target)
        if is_dir_mod:
            for name in re.findall(r"^\s*(?:pub(?:\([^)]*\))?\s+)?use\s+(\w+)::", text, flags=re.M):
                if here + (name,) in mods:
                    edges[m].add(here + (name,))
    # Leave out ancestors and descendants.
    for m in edges:
        edges[m] = {t for t in edges[m] if t != m and t[: len(m)] != m and m[: len(t)] != t}
    return files, edges


def cycles(edges):
    # Tarjan's strongly connected components.
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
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

    sys.setrecursionlimit(10000)
    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def main():
    root = Path(__file__).resolve().parent.parent
    crates = sys.argv[1:] or CRATES
    found = 0
    for c in crates:
        for src in [root / c / "src", root / c / "tests"] if c != "tests" else [root / c / "src"]:
            if not src.is_dir():
                continue
            _, edges = crate_graph(src)
            for comp in cycles(edges):
                found += 1
                print(f"{src.relative_to(root)}: import circle among " + ", ".join("::".join(m) or "crate" for m in comp))
    if found:
        sys.exit(1)
    print(f"no import circle in {', '.join(crates)}")


if __name__ == "__main__":
    main()
