#!/usr/bin/env python3
"""Fails when the crate's modules depend on each other against the stated layers.

Reads every `crate::...` and `super::...` path in the non-test code of `src/` (everything before
a file's `#[cfg(test)]`), and checks:

1. the top-level modules: each may use only modules of an earlier layer in LAYERS (the order
   `src/lib.rs` and `docs/ARCHITECTURE.md` state);
2. inside every folder module: its files form no cycle (a `mod.rs` declaring and re-exporting
   its children is not an edge; a child using its parent's items is).

Usage: python3 tests/check_layers.py   (from the repository root; exit 1 with the offending edges)
"""
import pathlib
import re
import sys

# Bottom to top; a module may use the modules of the layers before its own.
LAYERS = [
    ["limits", "atomic_file", "progress", "statistics", "parallel", "geo"],
    ["params", "instance"],
    ["model"],
    ["evaluation"],
    ["hover_selection"],
    ["solvers"],
    ["policy"],
    ["plan"],
    ["interfaces", "export"],
    ["session"],
    ["px4"],
    ["logging"],
    ["ros"],
]

SRC = pathlib.Path(__file__).resolve().parent.parent / "src"


def module_of(path):
    """`src/ros/node.rs` -> ("ros", "node"); `src/ros/mod.rs` -> ("ros",)."""
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "mod":
        parts.pop()
    return tuple(parts)


def code_of(path):
    text = path.read_text()
    text = text.split("#[cfg(test)]", 1)[0]
    return "\n".join(line.split("//", 1)[0] for line in text.splitlines())


def expand(path_text):
    """`a::{b, c::{d, e}}` -> [a::b, a::c::d, a::c::e]; a plain path -> [it]."""
    path_text = re.sub(r"\s+", "", path_text)
    if "{" not in path_text:
        return [path_text]
    head, rest = path_text.split("{", 1)
    inner = rest[: rest.rindex("}")]
    items, depth, current = [], 0, ""
    for ch in inner:
        if ch == "," and depth == 0:
            items.append(current)
            current = ""
            continue
        depth += ch == "{"
        depth -= ch == "}"
        current += ch
    items.append(current)
    return [p for item in items if item for p in expand(head + item)]


def references(path, modules):
    """The modules (as tuples) that the file at `path` names."""
    own = module_of(path)
    code = code_of(path)
    found = set()
    uses = re.findall(r"\buse\s+([^;]+);", code, flags=re.S)
    inline = re.findall(r"\b((?:crate|super)(?:::\w+)+)", re.sub(r"\buse\s+[^;]+;", "", code, flags=re.S))
    for text in [p for u in uses for p in expand(u)] + inline:
        segments = text.split("::")
        if segments[0] == "crate":
            target = segments[1:]
        elif segments[0] == "super":
            parent = list(own[:-1]) if path.name != "mod.rs" else list(own[:-1])
            target = parent + segments[1:]
        else:
            continue
        # The longest prefix that is a module of the crate.
        for length in range(len(target), 0, -1):
            if tuple(target[:length]) in modules:
                found.add(tuple(target[:length]))
                break
    found.discard(own)
    return found


def cycle(graph):
    """One cycle of `graph` (a list of nodes), or None."""
    state, stack = {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for successor in sorted(graph.get(node, ())):
            if state.get(successor) == "open":
                return stack[stack.index(successor):] + [successor]
            if successor not in state:
                found = visit(successor)
                if found:
                    return found
        state[node] = "done"
        stack.pop()
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def main():
    files = [p for p in SRC.rglob("*.rs") if "bin" not in p.relative_to(SRC).parts and p.name != "lib.rs"]
    modules = {module_of(p) for p in files}
    edges = {module_of(p): references(p, modules) for p in files}
    problems = []

    layer_of = {name: index for index, names in enumerate(LAYERS) for name in names}
    for top in sorted({m[0] for m in modules}):
        if top not in layer_of:
            problems.append(f"module `{top}` is in no layer of tests/check_layers.py")
    for source, targets in sorted(edges.items()):
        for target in sorted(targets):
            a, b = source[0], target[0]
            if a != b and a in layer_of and b in layer_of and layer_of[b] >= layer_of[a]:
                problems.append(f"{'::'.join(source)} uses {'::'.join(target)}: `{b}` is not below `{a}`")

    for parent in sorted({m[:-1] for m in modules if len(m) > 1}):
        children = {m for m in modules if len(m) > len(parent) and m[: len(parent)] == parent}
        graph = {}
        for source in children:
            child = source[: len(parent) + 1]
            for target in edges[source]:
                if target[: len(parent)] == parent and len(target) > len(parent):
                    other = target[: len(parent) + 1]
                    if other != child:
                        graph.setdefault(child, set()).add(other)
        found = cycle(graph)
        if found:
            problems.append("cycle in " + ("::".join(parent) or "crate") + ": " + " -> ".join("::".join(m) for m in found))

    for problem in problems:
        print(f"layers: {problem}", file=sys.stderr)
    if problems:
        sys.exit(1)
    print(f"layers: {len(modules)} modules, no cycle, every top-level module uses only lower layers")


main()
