"""The compiled kernels' arguments stay grouped: no kernel takes more than ``MAX_POSITIONAL`` positional parameters,
and the named tuples that carry the groups are read by name, never by position.

Read off the package's source (its syntax tree), so a kernel added with a long argument list, or a group read as
``points[3]``, fails here naming the file, the line and the function.
"""

from __future__ import annotations

import ast
from pathlib import Path

import flexland_env

PACKAGE = Path(flexland_env.__file__).parent
#: the most positional parameters a compiled kernel takes.
MAX_POSITIONAL = 15
#: kernels still above the limit, by "module path:function" (each must still be above it: the list only shrinks).
OVER_THE_LIMIT: set[str] = set()
#: the names under which the dynamics core's named tuples travel (as a variable, parameter or attribute).
GROUPS = {"points", "shell", "blocks", "gravity", "surface", "contact", "jets", "outputs", "history", "start", "stage",
          "poly", "polyhedron", "core", "unknowns", "motion", "around", "shared", "koiter"}


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        yield path.relative_to(PACKAGE).as_posix(), ast.parse(path.read_text(), filename=str(path))


def _is_kernel(node: ast.FunctionDef) -> bool:
    for decorator in node.decorator_list:
        target = decorator.func if isinstance(decorator, ast.Call) else decorator
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name in ("njit", "jit"):
            return True
    return False


def kernel_parameter_counts() -> dict[str, tuple[int, int]]:
    """``"module:function" -> (positional parameters, line)`` of every compiled kernel of the package."""
    counts = {}
    for module, tree in _modules():
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef) and _is_kernel(node):
                counts[f"{module}:{node.name}"] = (len(node.args.posonlyargs) + len(node.args.args), node.lineno)
    return counts


def group_index_reads() -> list[str]:
    """``"module:line expression"`` of every read of a group by a bare number (``points[3]``, ``core.shell[4]``)."""
    found = []
    for module, tree in _modules():
        for node in ast.walk(tree):
            if not isinstance(node, ast.Subscript):
                continue
            index = node.slice.operand if isinstance(node.slice, ast.UnaryOp) else node.slice
            if not (isinstance(index, ast.Constant) and isinstance(index.value, int)):
                continue
            value = node.value
            name = value.attr if isinstance(value, ast.Attribute) else getattr(value, "id", None)
            if name in GROUPS:
                found.append(f"{module}:{node.lineno} {ast.unparse(node)}")
    return found


def test_no_kernel_takes_more_than_the_limit_of_positional_parameters():
    counts = kernel_parameter_counts()
    assert len(counts) > 100, "the scan must see the package's kernels"
    over = {name: n for name, (n, _) in counts.items() if n > MAX_POSITIONAL}
    unexpected = {name: n for name, n in over.items() if name not in OVER_THE_LIMIT}
    assert not unexpected, f"kernels above {MAX_POSITIONAL} positional parameters (group them): {unexpected}"
    fixed = OVER_THE_LIMIT - set(over)
    assert not fixed, f"now within the limit: take them off OVER_THE_LIMIT: {sorted(fixed)}"


def test_the_scan_counts_a_long_kernel():
    """The parameter count is that of the source (here a kernel of the dynamics core with grouped arguments)."""
    counts = kernel_parameter_counts()
    assert counts["dynamics/forces.py:evaluate"][0] == 9
    assert counts["dynamics/steppers/rigid.py:rigid_step"][0] == 7


def test_no_group_is_read_by_position():
    assert group_index_reads() == []
