"""Loading HERON's bundled data tables (YAML/JSON under `heron/data/`), cached."""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from typing import Any

import yaml


@cache
def data_table(name: str) -> Any:
    """Parse `heron/data/<name>` once per process."""
    text = (resources.files("heron.data") / name).read_text(encoding="utf-8")
    return json.loads(text) if name.endswith(".json") else yaml.safe_load(text)
