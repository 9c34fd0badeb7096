"""Generate ``docs/scene-format.md`` from the scene schema: ``python -m lamella.scene.docs``
writes it; ``--check`` exits 1 if the committed file is out of date."""

from __future__ import annotations

import sys
from pathlib import Path

from pydantic import BaseModel

from lamella.scene.schema import SCHEMA_VERSION, Scene

HEADER = f"""# Scene file format (schema version {SCHEMA_VERSION})

Generated from `src/lamella/scene/schema.py` by `python -m lamella.scene.docs`; do not edit by
hand. A scene is one TOML file; every table below is optional except `[scene]` and `[geometry]`,
and every key has the default shown. Units are SI. Unknown keys are errors. `lamella schema`
prints the same as a JSON Schema; `lamella validate FILE` checks a file; `lamella run FILE --set
key.path=value` overrides a value. The presets in `src/lamella/scene/presets/` are examples.
"""


def _type(prop: dict) -> str:
    """A short type name from a JSON Schema property."""
    if "enum" in prop:
        return "one of " + ", ".join(f"`{v!r}`" for v in prop["enum"])
    if "const" in prop:
        return f"`{prop['const']!r}`"
    if "anyOf" in prop:
        kinds = [_type(p) for p in prop["anyOf"] if p.get("type") != "null"]
        optional = any(p.get("type") == "null" for p in prop["anyOf"])
        return " or ".join(kinds) + (" (optional)" if optional else "")
    if "$ref" in prop:
        return "table"
    kind = prop.get("type", "")
    if kind == "array":
        items = prop.get("prefixItems") or [prop.get("items", {})]
        names = {_type(i) for i in items}
        count = f"{len(items)} " if "prefixItems" in prop else ""
        return f"array of {count}{'/'.join(sorted(names))}s"
    bounds = [f"{op} {prop[key]}" for key, op in (("exclusiveMinimum", ">"), ("minimum", ">="),
                                                   ("exclusiveMaximum", "<"), ("maximum", "<="))
              if key in prop]
    return {"number": "number", "integer": "integer", "boolean": "boolean",
            "string": "string"}.get(kind, kind) + (f" ({', '.join(bounds)})" if bounds else "")


def _table(name: str, model: type[BaseModel], lines: list[str]) -> None:
    schema = model.model_json_schema()["properties"]
    lines += [f"## `[{name}]`", ""]
    doc = (model.__doc__ or "").strip().split("\n")[0]
    if doc and not doc.startswith("A TOML table"):
        lines += [doc, ""]
    lines += ["| key | type | default | meaning |", "|---|---|---|---|"]
    nested = []
    for key, field in model.model_fields.items():
        annotation = field.annotation
        sub = next((a for a in (annotation, *getattr(annotation, "__args__", ()))
                    if isinstance(a, type) and issubclass(a, BaseModel)), None)
        kind = _type(schema[key])
        if sub is not None:
            if "list" in str(annotation):
                kind = f"array of tables `[[{name}.{key}]]`"
            else:
                kind = f"table `[{name}.{key}]`"
            nested.append((f"{name}.{key}", sub))
        if field.is_required():
            default = "required"
        elif sub is not None:
            default = "(below)" if "list" not in str(annotation) else "none"
        else:
            default = f"`{field.get_default(call_default_factory=True)!r}`"
        lines.append(f"| `{key}` | {kind} | {default} | {field.description or ''} |")
    lines.append("")
    for sub_name, sub in nested:
        _table(sub_name, sub, lines)


def render() -> str:
    """The Markdown text."""
    lines = [HEADER]
    for key, field in Scene.model_fields.items():
        model = field.annotation
        if isinstance(model, type) and issubclass(model, BaseModel):
            _table(key, model, lines)
        else:
            lines += [f"## `{key}`", "", f"{field.description}", ""]
    return "\n".join(lines).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    path = Path(__file__).resolve().parents[3] / "docs" / "scene-format.md"
    text = render()
    if "--check" in argv:
        if not path.exists() or path.read_text() != text:
            print(f"{path} is out of date: run python -m lamella.scene.docs", file=sys.stderr)
            return 1
        return 0
    path.write_text(text)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
