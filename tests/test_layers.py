"""The package's layers hold: no module imports from a layer above its own (the order in ``esparkour/__init__.py``).

Why: data flows one way, world -> sensors -> envs -> ... -> stages; an import back up the layers ties a low module to
a high one's changes (and to its import time). Imports inside functions go the same way, and each says why it is
inside one: it defers a heavy import (``deferred``) or breaks an import cycle (``cycle``).
"""

from __future__ import annotations

import ast
import io
import re
import tokenize
from pathlib import Path

import pytest

import esparkour

PACKAGE = Path(esparkour.__file__).resolve().parent


def order_line(text: str) -> str:
    """The layer order a text writes as indented lines ``a, b < c < ...``, lowest first, joined into one."""
    return " ".join(ln.strip() for ln in text.splitlines() if ln.startswith("    ") and "<" in ln)


def layer_order() -> dict[str, int]:
    """Each layer's rank, from the order in the package docstring."""
    return {
        name.strip(): rank
        for rank, names in enumerate(order_line(esparkour.__doc__).split("<"))
        for name in names.split(",")
    }


def layer_of(module: str) -> str:
    """The layer of a module ``esparkour.X[.Y...]``: its subpackage or top-level module X (the package itself:
    errors')."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "errors"


def modules() -> list[tuple[str, Path]]:
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        found.append((".".join(parts[:-1] if parts[-1] == "__init__" else parts), path))
    return found


def imports(path: Path, module: str) -> list[tuple[int, str, bool]]:
    """(line, imported esparkour module, inside a function) for every esparkour import of ``path``."""
    tree = ast.parse(path.read_text())
    inner = {
        id(sub)
        for node in ast.walk(tree)
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
        for sub in ast.walk(node)
    }
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: resolved against this module's package
                package = module.split(".")[: len(module.split(".")) - node.level + (path.name == "__init__.py")]
                base = ".".join([*package, base] if base else package)
            names = [base]
        else:
            continue
        found += [(node.lineno, n, id(node) in inner) for n in names if n == "esparkour" or n.startswith("esparkour.")]
    return found


def comments(path: Path) -> dict[int, str]:
    tokens = tokenize.generate_tokens(io.StringIO(path.read_text()).readline)
    return {t.start[0]: t.string for t in tokens if t.type == tokenize.COMMENT}


def test_the_order_names_every_layer_once():
    order = layer_order()
    layers = {layer_of(m) for m, _ in modules()}
    assert layers <= set(order), (
        f"layers missing from the order in esparkour/__init__.py: {sorted(layers - set(order))}"
    )
    assert (
        order["world"]
        < order["envs"]
        < order["policies"]
        < order["algorithms"]
        < order["stages"]
        < order["diagnostics"]
    )


def test_the_docs_give_the_packages_order():
    assert order_line((PACKAGE.parent / "docs" / "README.md").read_text()) == order_line(esparkour.__doc__)


@pytest.mark.parametrize("module, path", modules(), ids=[m for m, _ in modules()])
def test_no_module_imports_from_a_layer_above_its_own(module, path):
    order = layer_order()
    mine = order[layer_of(module)]
    upward = [
        f"line {line}: {target} ({layer_of(target)})"
        for line, target, _ in imports(path, module)
        if order[layer_of(target)] > mine
    ]
    assert not upward, f"{module} ({layer_of(module)}) imports up the layers: {upward}"


def test_every_import_inside_a_function_says_why_it_is_there():
    """A comment with ``deferred`` or ``cycle`` on a line of the import's block (its run of imports and blank lines) or
    on the line above it."""
    unexplained = []
    for module, path in modules():
        source = path.read_text()
        tree, notes, text = ast.parse(source), comments(path), source.splitlines()
        for node in ast.walk(tree):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            inner = [sub for sub in ast.walk(node) if isinstance(sub, (ast.Import, ast.ImportFrom))]
            block_lines = {n for sub in inner for n in range(sub.lineno, sub.end_lineno + 1)}
            for sub in inner:
                first, last = sub.lineno, sub.end_lineno
                while first - 1 in block_lines or (first > 1 and not text[first - 2].strip()):
                    first -= 1
                while last + 1 in block_lines or (last < len(text) and not text[last].strip()):
                    last += 1
                why = " ".join(notes.get(n, "") for n in range(first - 1, last + 1))
                if not re.search(r"\b(deferred|cycle)\b", why):
                    unexplained.append(f"{module}:{sub.lineno}")
    assert not unexplained, (
        f"imports inside functions need a '# deferred: ...' or '# cycle: ...' comment: {unexplained}"
    )


def test_the_check_sees_an_import_up_the_layers(tmp_path):
    """The test itself: an import of a stage from the world is caught, one of the world from a stage is not."""
    order = layer_order()
    low = tmp_path / "terrain.py"
    low.write_text("from esparkour.stages.evaluate import run\n")
    assert [order[layer_of(t)] > order["world"] for _, t, _ in imports(low, "esparkour.world.terrain")] == [True]
    high = tmp_path / "evaluate.py"
    high.write_text("def run():\n    from esparkour.world import terrain  # deferred: a test\n")
    assert [
        (order[layer_of(t)] > order["stages"], inside) for _, t, inside in imports(high, "esparkour.stages.evaluate")
    ] == [(False, True)]
