"""Test session set-up shared by the tests, the modules' doctests and the docs' examples."""

from __future__ import annotations

import os
import shutil
import tempfile


def pytest_configure(config) -> None:
    # envelopes computed from meshes are kept on disk between runs (dynsimp.io.envelope_cache):
    # a session starts with an empty cache of its own, and never writes to the user's
    folder = tempfile.mkdtemp(prefix="dynsimp-test-cache-")
    os.environ["DYNSIMP_CACHE_DIR"] = folder
    config.add_cleanup(lambda: shutil.rmtree(folder, ignore_errors=True))
