"""Command-line flags generated from the config dataclasses, read from their source with :mod:`ast`.

Each flag's help is its field's docstring (the string literal under the field) plus the default,
and its type comes from the annotation, so a default is written once, in the dataclass. Nothing is
imported to build the parser (``houseditto --help`` stays fast): the source files are parsed, and a
default is evaluated from literals, module constants (followed through ``from ... import``), other
dataclasses' defaults, a preset built by calling a dataclass, ``packaged(NAME)`` and a few numeric
functions. A default it cannot evaluate is left out of the help rather than guessed.
"""

from __future__ import annotations

import argparse
import ast
import math
from dataclasses import dataclass, replace
from functools import cache
from pathlib import Path

_PKG_ROOT = Path(__file__).resolve().parents[1]
_UNKNOWN = object()


@dataclass(frozen=True)
class FieldDoc:
    """One dataclass field as written in the source."""

    name: str
    """The field's name."""
    annotation: str
    """Its annotation, as source text (e.g. ``"tuple[str, ...]"``)."""
    default: object
    """Its default value, evaluated (``_UNKNOWN`` when it has none or it cannot be evaluated)."""
    doc: str
    """Its docstring (empty when it has none)."""


@cache
def _module(name: str) -> ast.Module:
    rel = Path(*name.split(".")[1:])
    path = _PKG_ROOT / rel.with_suffix(".py")
    if not path.is_file():
        path = _PKG_ROOT / rel / "__init__.py"
    return ast.parse(path.read_text(encoding="utf-8"))


def _lookup(module: str, name: str) -> tuple[str, ast.AST] | None:
    """Where ``name`` is defined, starting in ``module``: (defining module, its ClassDef or value node)."""
    for node in _module(module).body:
        if isinstance(node, ast.ClassDef) and node.name == name:
            return module, node
        if isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            if any(isinstance(t, ast.Name) and t.id == name for t in targets) and node.value is not None:
                return module, node.value
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("houseditto"):
            for a in node.names:
                if (a.asname or a.name) == name:
                    return _lookup(node.module, a.name)
    return None


@cache
def config_fields(module: str, cls: str) -> dict[str, FieldDoc]:
    """The fields of dataclass ``cls`` of ``module`` (its bases' first), by name."""
    found = _lookup(module, cls)
    if found is None or not isinstance(found[1], ast.ClassDef):
        raise LookupError(f"{module}.{cls} is not a class")
    mod, node = found
    out: dict[str, FieldDoc] = {}
    for base in node.bases:
        if isinstance(base, ast.Name):
            out.update(config_fields(mod, base.id))
    body = node.body
    for i, stmt in enumerate(body):
        if isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name):
            nxt = body[i + 1] if i + 1 < len(body) else None
            doc = (nxt.value.value if isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
                   and isinstance(nxt.value.value, str) else "")
            default = _evaluate(mod, stmt.value) if stmt.value is not None else _UNKNOWN
            out[stmt.target.id] = FieldDoc(stmt.target.id, ast.unparse(stmt.annotation), default, " ".join(doc.split()))
    return out


def constant(module: str, name: str):
    """The value of module-level ``name`` in ``module`` (evaluated as a default would be)."""
    found = _lookup(module, name)
    return _UNKNOWN if found is None else _evaluate(found[0], found[1])


def preset_names(module: str, name: str) -> list[str]:
    """The keys of the module-level dict literal ``name`` (a presets table)."""
    found = _lookup(module, name)
    if found is None or not isinstance(found[1], ast.Dict):
        raise LookupError(f"{module}.{name} is not a dict literal")
    return [k.value for k in found[1].keys if isinstance(k, ast.Constant)]


class Shipped(str):
    """A packaged checkpoint path; shown in help by its file name."""


_FUNCS = {"float": float, "int": int, "str": str, "tuple": tuple, "np.rad2deg": math.degrees,
          "np.deg2rad": math.radians}


def _evaluate(module: str, node: ast.AST):
    try:
        return ast.literal_eval(node)
    except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError):
        pass
    if isinstance(node, ast.Name):
        found = _lookup(module, node.id)
        return _UNKNOWN if found is None or isinstance(found[1], ast.ClassDef) else _evaluate(*found)
    if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
        found = _lookup(module, node.value.id)
        if found is None:
            return _UNKNOWN
        if isinstance(found[1], ast.ClassDef):  # a dataclass field's default
            f = config_fields(found[0], node.value.id).get(node.attr)
            return _UNKNOWN if f is None else f.default
        if isinstance(found[1], ast.Call):  # a preset instance: its keyword, else its class's default
            return _call_attribute(found[0], found[1], node.attr)
        return _UNKNOWN
    if isinstance(node, ast.Lambda):
        return _evaluate(module, node.body)
    if isinstance(node, ast.Call):
        fn = ast.unparse(node.func)
        args = [_evaluate(module, a) for a in node.args]
        if any(a is _UNKNOWN for a in args):
            return _UNKNOWN
        if fn == "packaged" and len(args) == 1:
            return Shipped(args[0])
        if fn in _FUNCS:
            return _FUNCS[fn](*args)
        if fn == "field":
            for kw in node.keywords:
                if kw.arg == "default":
                    return _evaluate(module, kw.value)
                if kw.arg == "default_factory":
                    return _evaluate(module, kw.value)
    return _UNKNOWN


def _call_attribute(module: str, call: ast.Call, attr: str):
    for kw in call.keywords:
        if kw.arg == attr:
            return _evaluate(module, kw.value)
    f = config_fields(module, ast.unparse(call.func)).get(attr)
    return _UNKNOWN if f is None else f.default


def _show(value) -> str:
    if isinstance(value, Shipped):
        return f"the shipped {Path(value).name}"
    if isinstance(value, tuple):
        return " ".join(str(v) for v in value) if value else "none"
    if isinstance(value, str):
        return repr(value) if value == "" else value
    return f"{value:g}" if isinstance(value, float) else str(value)


def _type_of(annotation: str):
    for name, t in (("int", int), ("float", float), ("str", str)):
        if annotation.startswith(name) or annotation.startswith(f"tuple[{name}"):
            return t
    return str


@dataclass(frozen=True)
class Flag:
    """A flag bound to a config field: ``houseditto VERB --flag`` sets ``config.field``."""

    config: tuple[str, str]
    """(module, class) of the config dataclass."""
    field: str
    """The field the flag sets."""
    flags: tuple[str, ...] = ()
    """The option strings (default: ``--field-name``)."""
    extra: str = ""
    """Text added after the field's docstring."""
    show_default: bool = True
    """Append the field's default to the help."""
    help: str = ""
    """Help text used instead of the field's docstring."""


def add_flag(parser: argparse.ArgumentParser, spec: Flag, dest: str | None = None, **kwargs) -> None:
    """Add ``spec`` to ``parser``: type, nargs and help from the field; the default stays ``None``
    (not given), so that the command overrides only what the user typed (:func:`given`)."""
    f = config_fields(*spec.config)[spec.field]
    text = spec.help or (f.doc.rstrip(".").replace("``", "") if f.doc else spec.field.replace("_", " "))
    if spec.extra:
        text += f"; {spec.extra}"
    if spec.show_default and f.default is not _UNKNOWN and kwargs.get("action") is None:
        text += f" (default: {_show(f.default)})"
    kw = {"help": text.replace("%", "%%"), "default": None, "dest": dest or spec.field}
    if kwargs.get("action") is None:
        kw["type"] = _type_of(f.annotation)
        if f.annotation.startswith("tuple[") and f.annotation.endswith(", ...]"):
            kw["nargs"] = "*" if f.default == () else "+"
        if f.annotation.startswith("float") or f.annotation.startswith("int"):
            kw["metavar"] = "X" if "float" in f.annotation else "N"
    kw.update(kwargs)
    parser.add_argument(*(spec.flags or ("--" + spec.field.replace("_", "-"),)), **kw)


def given(args, names) -> dict:
    """``{field: value}`` of the flags in ``names`` the user gave (lists back into tuples)."""
    out = {}
    for n in names:
        v = getattr(args, n, None)
        if v is not None:
            out[n] = tuple(v) if isinstance(v, list) else v
    return out


def apply(cfg, args, names):
    """``cfg`` with the given flags of ``names`` replaced (:func:`given`)."""
    return replace(cfg, **given(args, names))
