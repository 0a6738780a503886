"""``python -m studies.bench``: the benchmark suites."""

import sys

from studies.bench import main

sys.exit(main())
