"""YAML configs -> validated, typed objects.

Every config model derives from `grasptool.strict_model.StrictModel` (unknown keys are errors).
`load_model` reads a YAML file and turns any problem into one `ConfigError` line naming the
file, the key and, where the value is one of a fixed set, the allowed values.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, TypeVar, get_args, get_origin

import yaml

from grasptool.errors import ConfigError

if TYPE_CHECKING:
    from pydantic import BaseModel, ValidationError

# pydantic is imported where a model is validated, not here: it is ~0.1 s of every call, and what
# needs only paths and YAML (`--help` with its config defaults, resolve_named) needs none of it.
# The models' base class is grasptool.strict_model.StrictModel.
M = TypeVar("M", bound="BaseModel")

CONFIG_ROOT = Path(__file__).resolve().parent.parent / "configs"


# libyaml's parser where PyYAML has it: the same documents as the pure-Python SafeLoader (every
# bundled config compared) in an eighth of the time, a few ms of every call that reads configs
YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def parse_yaml(text: str) -> Any:
    """`yaml.safe_load` with the C parser when available (same documents, same error types)."""
    return yaml.load(text, Loader=YAML_LOADER)  # noqa: S506 - a safe loader


def read_yaml(path: str | Path) -> Any:
    path = Path(path)
    try:
        if not path.exists():
            raise ConfigError(f"{path}: config file not found")
        if path.is_dir():
            raise ConfigError(f"{path}: is a directory, expected a YAML file")
        text = path.read_text(encoding="utf-8")
    except PermissionError:
        raise ConfigError(f"{path}: cannot read config (permission denied)") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read config ({exc.__class__.__name__}: {exc})") from None
    try:
        return parse_yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{path}: invalid YAML{where}: {problem}") from None


def _allowed_keys(model: type[BaseModel], loc: tuple) -> list[str]:
    """Field names of the sub-model at `loc` (to list the allowed keys for an unknown key)."""
    current: Any = model
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        fields = getattr(current, "model_fields", {})
        if part not in fields:
            return []
        current = _unwrap_model(fields[part].annotation)
        if current is None:
            return []
    return sorted(getattr(current, "model_fields", {}))


def _unwrap_model(annotation):
    from pydantic import BaseModel

    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in get_args(annotation) or ():
        found = _unwrap_model(arg)
        if found is not None:
            return found
    return None


def format_validation_error(source: str, model: type[BaseModel], exc: ValidationError) -> str:
    parts = []
    for err in exc.errors():
        loc = tuple(err.get("loc", ()))
        key = ".".join(str(p) for p in loc) or "(top level)"
        if err["type"] == "extra_forbidden":
            allowed = _allowed_keys(model, loc)
            msg = f"unknown key '{key}'" + (f" (allowed: {', '.join(allowed)})" if allowed else "")
        elif err["type"] == "literal_error":
            expected = err.get("ctx", {}).get("expected", "")
            msg = f"key '{key}': value {err.get('input')!r} is not allowed (allowed: {expected})"
        elif err["type"] == "missing":
            msg = f"missing required key '{key}'"
        else:
            msg = f"key '{key}': {err['msg']} (got {err.get('input')!r})"
        parts.append(msg)
    return f"{source}: " + "; ".join(parts)


def validate(model: type[M], data: Any, source: str = "config") -> M:
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping of keys to values, got {type(data).__name__}")
    from pydantic import ValidationError  # loaded already: `model` is a pydantic model

    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(source, model, exc)) from None


def load_model(model: type[M], path: str | Path | None, overrides: dict | None = None) -> M:
    """Load `path` (or the model's defaults when None) into `model`, then apply `overrides`
    (e.g. from command-line options; None values are ignored; dotted keys set nested values)."""
    data: dict = {}
    source = "defaults"
    if path is not None:
        raw = read_yaml(path)
        source = str(path)
        if raw is not None and not isinstance(raw, dict):
            raise ConfigError(f"{path}: expected a mapping of keys to values, got {type(raw).__name__}")
        data = dict(raw or {})
    for key, value in (overrides or {}).items():
        if value is None:
            continue
        # dotted keys reach nested sections: "table.distance_threshold"
        *parents, leaf = key.split(".")
        node = data
        for part in parents:
            child = node.get(part)
            node[part] = dict(child) if isinstance(child, dict) else {}
            node = node[part]
        node[leaf] = value
    if overrides and any(v is not None for v in overrides.values()):
        source = f"{source} + command-line options"
    return validate(model, data, source)


def read_model_json(path: str | Path, schema: str, what: str, kind: str) -> dict:
    """A model file (JSON) whose `schema` must be `schema`. `what` and `kind` name it in the
    errors ("cannot read the C-shape ranker model", "not a C-shape ranker model"). Raises
    ConfigError when it cannot be read or is another file."""
    import json

    path = Path(path)
    try:
        d = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{path}: cannot read {what} ({exc})") from exc
    found = d.get("schema") if isinstance(d, dict) else None
    if found != schema:
        raise ConfigError(f"{path}: not {kind} (schema {found!r}, expected {schema})")
    return d


def default_config_path(kind: str, name: str) -> Path:
    """configs/<kind>/<name>.yaml of this checkout (e.g. ('grippers', 'lacquey_fetch'))."""
    return CONFIG_ROOT / kind / f"{name}.yaml"


def resolve_named(kind: str, name_or_path: str | Path) -> Path:
    """A config given either as a path or as a bare name of a bundled config."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return p
    candidate = default_config_path(kind, str(name_or_path))
    if candidate.exists():
        return candidate
    known = sorted(q.stem for q in (CONFIG_ROOT / kind).glob("*.yaml"))
    raise ConfigError(f"unknown {kind[:-1] if kind.endswith('s') else kind} '{name_or_path}' (known: {', '.join(known)})")


def literal_values(tp) -> list:
    """The allowed values of a Literal type (for help texts)."""
    if get_origin(tp) is Literal:
        return list(get_args(tp))
    return []


__all__ = [
    "read_model_json",
    "load_model",
    "validate",
    "read_yaml",
    "resolve_named",
    "default_config_path",
    "CONFIG_ROOT",
]
