"""``python -m mavplan.cli``."""

from mavplan.cli import _entry

_entry()
