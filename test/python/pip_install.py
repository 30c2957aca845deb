# SPDX-License-Identifier: BSD-3-Clause
"""`pip install .` into a fresh virtual environment (python -m venv --system-site-packages,
as scripts/setup.sh makes .venv: Debian's numpy and matplotlib visible), then `import
parakin` and the example script from outside the source tree. pip builds the wheel in an
isolated environment with scikit-build-core and pybind11 from PyPI (pyproject.toml).
Exit 77 (ctest SKIP) when the venv module is missing or PyPI is unreachable.

usage: pip_install.py SOURCE_DIR WORK_DIR
"""

import os
import shutil
import socket
import subprocess
import sys
import time

source, work = sys.argv[1], sys.argv[2]
try:
    socket.create_connection(("pypi.org", 443), timeout=10).close()
except OSError as e:
    print(f"pip_install: PyPI unreachable ({e})")
    sys.exit(77)
venv = os.path.join(work, "pip-venv")
shutil.rmtree(venv, ignore_errors=True)
os.makedirs(work, exist_ok=True)
if subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", venv]).returncode != 0:
    print("pip_install: python3 -m venv failed (Debian: python3-venv)")
    sys.exit(77)
python = os.path.join(venv, "bin", "python")
env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
start = time.monotonic()
subprocess.run([python, "-m", "pip", "install", "--disable-pip-version-check", "-q", source], check=True, env=env)
print(f"pip_install: pip install . took {time.monotonic() - start:.0f} s")
subprocess.run([python, "-c", "import parakin, parakin.stream, parakin.plot; "
                "print(parakin.fdp(parakin.Model.builtin('example'), [[1.473550925, -2.203317106, 1.813900369], "
                "[1.365411446, -2.159415481, 1.601548489], [1.512361271, -2.431260684, 1.638358332]], "
                "'111/110/001'))"], check=True, cwd=work, env=env)
png = os.path.join(work, "pip-modes.png")
subprocess.run([python, os.path.join(source, "examples", "python", "assembly_modes.py"), png], check=True, cwd=work,
               env=env)
assert os.path.getsize(png) > 10000
