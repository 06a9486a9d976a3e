"""YAML parameter files loaded into frozen, validated dataclasses."""
from companion.config.schema import ConfigError, load_yaml_file, parse_section

__all__ = ["ConfigError", "load_yaml_file", "parse_section"]
