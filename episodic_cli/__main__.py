"""`python -m episodic_cli`: the same as the `episodic` console script."""

from episodic_cli.cli.main import console

if __name__ == "__main__":
    console()
