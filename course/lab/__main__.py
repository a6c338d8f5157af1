"""``python -m course.lab``: open the course in JupyterLab (:func:`course.lab.launch.main`)."""

import sys

from course.lab.launch import main

sys.exit(main())
