"""The native kernels, built at install time (issue 17); everything else is in pyproject.toml.

The extension is optional: where no C compiler is found, or the build fails, ``pip install``
still succeeds and the solve kernels run on the numpy backend, 2–5× slower on long records
(``python -c "import sixdof_id.kernels.native"`` fails there).  -ffp-contract=off keeps
a·b + c two roundings, as numpy computes it, so the native and numpy backends agree to the
last bit where their operations agree (-O3 reorders no floating-point arithmetic).
"""

import runpy
import sys
from pathlib import Path

from setuptools import Extension, setup

_CSRC = Path(__file__).resolve().parent / "sixdof_id" / "kernels" / "csrc"
#: compiled into the library, checked by kernels/native.py against the sources beside it
_HASH = runpy.run_path(str(_CSRC.parent / "source_hash.py"))["source_hash"](_CSRC)

if sys.platform == "win32":
    _ARGS = ["/O2", "/fp:precise"]
else:
    _ARGS = ["-O3", "-std=c99", "-ffp-contract=off", "-fno-strict-aliasing"]

setup(
    ext_modules=[
        Extension(
            "sixdof_id.kernels._native",
            sources=[
                "sixdof_id/kernels/csrc/module.c",
                "sixdof_id/kernels/csrc/regressors.c",
                "sixdof_id/kernels/csrc/dot_form.c",
                "sixdof_id/kernels/csrc/json_records.c",
                "sixdof_id/kernels/csrc/sosfilt.c",
                "sixdof_id/kernels/csrc/joint_tree.c",
            ],
            depends=[
                "sixdof_id/kernels/csrc/body.h",
                "sixdof_id/kernels/csrc/native.h",
                "sixdof_id/kernels/source_hash.py",
            ],
            define_macros=[("SX_SOURCE_HASH", f'"{_HASH}"')],
            extra_compile_args=_ARGS,
            optional=True,
        )
    ]
)
