"""Make the plugin and the test helpers importable however pytest is started.

From this folder, from the plugin's, or from episodic's root (whose pytest uses
``--import-mode=importlib``, which puts no test folder on ``sys.path``). This folder goes at
the end of the path: its ``conftest`` must never shadow another project's by that name.
"""

import sys
from pathlib import Path

_HERE = Path(__file__).resolve().parent
if str(_HERE.parent) not in sys.path:
    sys.path.insert(0, str(_HERE.parent))  # a plain checkout, not installed
if str(_HERE) not in sys.path:
    sys.path.append(str(_HERE))  # conveyor_world, the tests' helpers
