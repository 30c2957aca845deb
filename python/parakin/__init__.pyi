# SPDX-License-Identifier: BSD-3-Clause
from ._parakin import *  # noqa: F401,F403
from ._parakin import __version__ as __version__

class CompiledModuleMissing(AttributeError): ...
