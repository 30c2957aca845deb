# SPDX-License-Identifier: BSD-3-Clause
"""Runs pytest on the files given (ctest's python_* tests); exit 77 (ctest SKIP) when
pytest is not installed (Debian: python3-pytest)."""

import sys

try:
    import pytest
except ImportError:
    print("pytest is not installed for", sys.executable, "(Debian: python3-pytest)")
    sys.exit(77)
sys.exit(pytest.main(["-q", "-p", "no:cacheprovider", *sys.argv[1:]]))
