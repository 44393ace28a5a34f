"""The ``stickleg`` command of an installed wheel: the stand-alone program
the wheel carries in ``stickleg/bin/``, run with this process's arguments
(the same binary as the CLI archive's)."""
import os
import sys


def binary() -> str:
    """The path of the bundled ``stickleg`` program."""
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), "bin", "stickleg")


def main() -> None:
    path = binary()
    if not os.access(path, os.X_OK):
        sys.exit(
            "stickleg: this install has no command-line program (it is in the "
            "wheel that .ci/artifacts builds; a `pip install ./python` from "
            "source has none): build it with `cargo build --release` in the "
            "repository and run target/release/stickleg"
        )
    os.execv(path, [path, *sys.argv[1:]])


if __name__ == "__main__":
    main()
