"""``python -m course.authoring``: the exercises' command.

``python -m course.authoring [--check] [--solutions DIR] [--exercises DIR]`` regenerates
``exercises/`` from ``solutions/`` (:func:`course.exercises.generate.main`);
``python -m course.authoring release DIR`` writes the student release
(:func:`course.exercises.release.main`). This module is only the documented command's name.
"""

import sys


def main(argv: list[str] | None = None) -> int:
    """Dispatch to the generator or to the release; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["release"]:
        from course.exercises.release import main as release_main

        return release_main(argv[1:])
    from course.exercises.generate import main as generate_main

    return generate_main(argv)


if __name__ == "__main__":
    sys.exit(main())
