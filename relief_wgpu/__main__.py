"""``python -m relief_wgpu`` is the ``relief-wgpu`` command."""

from .cli import main

raise SystemExit(main())
