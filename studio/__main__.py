"""``python -m studio`` is the ``auv-studio`` command."""

from studio.cli import main

raise SystemExit(main())
