"""Library calls a chapter's exercises may not use, checked on the submission's source.

Each chapter's list follows the "Not allowed" section of ``exercises/README.md`` and the
module docstring of ``solutions/<module>.py``. The check is static (``ast``): imports,
dotted names (through import aliases), ``getattr(module, "name")`` and string constants
(``importlib.import_module("cagelab.fast")``), docstrings excepted. A use inside a function
costs the exercises whose functions reach it (directly or through the module's helpers); a
use at module level costs every exercise of the chapter. The sandbox backs this up: the
compiled fast paths are not in the worker's view at all.

An entry is a dotted name (it matches itself and everything below it) or ``.attribute``
(any attribute of that name, for methods such as pyvista's ``mesh.ray_trace``).
"""
from __future__ import annotations

import ast

__all__ = ["FORBIDDEN", "forbidden_uses", "charged_exercises"]

_FAST = ["cagelab.fast"]     # the course's compiled references: off limits in every chapter

FORBIDDEN = {
    "mvc": ["igl.mean_value_coordinates", *_FAST],
    "harmonic": ["igl.harmonic", "igl.harmonic_weights", "igl.harmonic_integrated_from_laplacian_and_mass",
                 "igl.biharmonic_coordinates", "igl.bijective_composite_harmonic_mapping", "pyamg", *_FAST],
    "pmvc": ["trimesh.ray", ".ray_trace", "igl.ray_mesh_intersect", "igl.ray_triangle_intersect",
             "igl.embree", "embree", "pyembree", "embreex", "igl.mean_value_coordinates", *_FAST],
    "green": [*_FAST],
    "vhm": ["igl.arap_precomputation", "igl.arap_solve", "igl.arap", "igl.ARAPData", "igl.fit_rotations",
            "igl.polar_svd", "igl.polar_svd3x3", "igl.polar_dec", "scipy.linalg.polar", *_FAST],
    # cagelab.geometry.autocage's automatic_cage and cage_problems call this chapter back.
    "transfer": ["cagelab.geometry.autocage.automatic_cage", "cagelab.geometry.autocage.cage_problems",
                 "scipy.interpolate.RBFInterpolator", "scipy.interpolate.Rbf", "igl.arap_precomputation",
                 "igl.arap_solve", "igl.arap", "igl.ARAPData", "igl.fit_rotations", "igl.polar_svd",
                 "igl.polar_svd3x3", "igl.polar_dec", "scipy.linalg.polar", *_FAST],
}


def _matches(dotted, entry):
    if entry.startswith("."):
        return dotted.rsplit(".", 1)[-1] == entry[1:]
    return dotted == entry or dotted.startswith(entry + ".")


def _forbidden_entry(dotted, entries):
    return next((e for e in entries if _matches(dotted, e)), None)


class _Uses(ast.NodeVisitor):
    """Forbidden references of one module: (entry, line, top-level function or None), and
    which top-level functions each top-level function refers to."""

    def __init__(self, entries, aliases, functions):
        self.entries, self.aliases, self.functions = entries, aliases, functions
        self.uses, self.calls = [], {f: set() for f in functions}
        self.scope = None

    def report(self, dotted, node):
        entry = _forbidden_entry(dotted, self.entries) if dotted else None
        if entry:
            self.uses.append((entry, dotted, node.lineno, self.scope))

    def visit_FunctionDef(self, node):
        outer = self.scope
        if self.scope is None:
            self.scope = node.name
        self._skip_docstring(node)
        self.scope = outer

    visit_AsyncFunctionDef = visit_ClassDef = visit_FunctionDef     # a top-level class is a scope too

    def _skip_docstring(self, node):
        body = node.body
        if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
            body = body[1:]
        for child in [*getattr(node, "decorator_list", []), *body]:
            self.visit(child)
        args = getattr(node, "args", None)
        if args is not None:
            for default in [*args.defaults, *args.kw_defaults]:
                if default is not None:
                    self.visit(default)

    def visit_Import(self, node):
        for alias in node.names:
            self.report(alias.name, node)

    def visit_ImportFrom(self, node):
        if node.module and not node.level:
            self.report(node.module, node)
            for alias in node.names:
                self.report(f"{node.module}.{alias.name}", node)

    def visit_Name(self, node):
        if self.scope in self.calls and node.id in self.functions:
            self.calls[self.scope].add(node.id)
        self.report(self.aliases.get(node.id), node)

    def visit_Attribute(self, node):
        dotted = _dotted(node, self.aliases)
        if dotted:
            self.report(dotted, node)
        elif any(e.startswith(".") for e in self.entries):
            self.report(f"?.{node.attr}", node)
        self.generic_visit(node)

    def visit_Call(self, node):
        # getattr(igl, "harmonic"): the attribute named by a string
        if isinstance(node.func, ast.Name) and node.func.id == "getattr" and len(node.args) >= 2 \
                and isinstance(node.args[1], ast.Constant) and isinstance(node.args[1].value, str):
            base = _dotted(node.args[0], self.aliases)
            self.report(f"{base or '?'}.{node.args[1].value}", node)
        self.generic_visit(node)

    def visit_Constant(self, node):
        if isinstance(node.value, str):
            for word in node.value.replace("/", ".").split():
                self.report(word.strip("'\"`()[],;:"), node)


def _dotted(node, aliases):
    """``a.b.c`` for an attribute chain whose base is an imported name (resolved), else None."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name) or node.id not in aliases:
        return None
    return ".".join([aliases[node.id], *reversed(parts)])


def _aliases(tree):
    """{local name: dotted module or object} for every import of the module."""
    aliases = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.asname:
                    aliases[a.asname] = a.name
                else:
                    head = a.name.split(".")[0]
                    aliases[head] = head
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            for a in node.names:
                aliases[a.asname or a.name] = f"{node.module}.{a.name}"
    return aliases


def forbidden_uses(module, source, entries=None):
    """``(uses, calls)`` of a chapter module's source: the forbidden references as
    ``(entry, name used, line, top-level function or None)`` and the module's call graph
    ``{function: functions it refers to}``. A syntax error yields no uses (the import fails
    anyway, with its own message)."""
    entries = FORBIDDEN.get(module, _FAST) if entries is None else entries
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError):
        return [], {}
    functions = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))}
    visitor = _Uses(entries, _aliases(tree), functions)
    visitor._skip_docstring(tree)
    return visitor.uses, visitor.calls


def charged_exercises(module, source, exercises):
    """``{exercise id: message}`` of the exercises that lose their points; ``exercises`` are
    the chapter's :class:`~cagelab.grading.exercises.Exercise` records."""
    uses, calls = forbidden_uses(module, source)
    charged = {}
    for entry, used, line, scope in uses:
        where = f"{module}.py line {line}" + (f", in {scope}" if scope else ", at module level")
        message = (f"not allowed: {used.replace('?.', '')} ({where}); this chapter may not use "
                   f"{entry.lstrip('.')} (exercises/README.md, 'Not allowed')")
        for e in exercises:
            if scope is None or scope in _reachable(e.function, calls):
                charged.setdefault(e.id, message)
    return charged


def _reachable(function, calls):
    """``function`` and every top-level function it refers to, transitively."""
    seen, todo = set(), [function]
    while todo:
        f = todo.pop()
        if f not in seen:
            seen.add(f)
            todo.extend(calls.get(f, ()))
    return seen
