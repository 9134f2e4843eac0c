"""``python -m testbed.docs``: :func:`testbed.docs.build.main`."""

from testbed.docs.build import main

raise SystemExit(main())
