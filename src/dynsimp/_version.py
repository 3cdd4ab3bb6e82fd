"""The package version, in a leaf module that any layer may import (the report prints it).

Example:
    >>> from dynsimp._version import __version__
    >>> __version__.count(".")
    2
"""

__version__ = "0.1.0"
