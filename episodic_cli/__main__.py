"""`python -m episodic_cli`: the same as the `episodic` console script."""

from episodic_cli.cli.main import main

if __name__ == "__main__":
    main()
