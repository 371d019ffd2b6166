"""``python -m anat_mj.cli``: the same as the ``anat-mj`` command."""

from anat_mj.cli.main import main

raise SystemExit(main())
