"""``python -m langboot``: the same as the ``langboot`` command."""

from langboot.cli import main

if __name__ == "__main__":
    main()
