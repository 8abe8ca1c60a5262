"""``python -m relief_wgpu`` is the ``relief-wgpu`` command."""

from . import run_cli

raise SystemExit(run_cli())
