"""`--set section.key=value` overrides of the simulation's protocol and object physics, as the
evaluate command and the sensitivity study take them, and (evaluate) of an algorithm's config."""

from __future__ import annotations

from grasptool.errors import InputError


def parse_sets(items) -> tuple[dict, dict]:
    """`--set protocol.hold_time=2 --set physics.lateral_friction=0.1` -> (protocol overrides,
    physics overrides) as dotted keys for the config loaders; values are read as YAML."""
    found = parse_sections(items, ("protocol", "physics"))
    return found["protocol"], found["physics"]


def parse_sections(items, sections) -> dict[str, dict]:
    """`--set SECTION.KEY=VALUE` items -> {section: {dotted key: value}} for every section named
    (empty ones included); values are read as YAML. An item of another section is an error that
    lists the sections."""
    import yaml

    found: dict[str, dict] = {name: {} for name in sections}
    for item in items:
        key, sep, text = item.partition("=")
        section, dot, rest = key.strip().partition(".")
        if not sep or not dot or not rest or section not in found:
            raise InputError(f"--set {item!r}: expected SECTION.KEY=VALUE (e.g. {next(iter(found))}.KEY=VALUE), "
                             f"SECTION one of {', '.join(found)}")
        try:
            found[section][rest] = yaml.safe_load(text)
        except yaml.YAMLError:
            raise InputError(f"--set {item!r}: the value is not valid YAML") from None
    return found
