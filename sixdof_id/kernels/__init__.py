"""The numerics kernels: one implementation of each equation, three backends (STYLE §13).

:mod:`~sixdof_id.kernels.interface` names the operations; :mod:`~sixdof_id.kernels.numpy`
(the reference, numpy only), :mod:`~sixdof_id.kernels.native` (the same operations in C,
built at install) and :mod:`~sixdof_id.kernels.compiled` (numba, optional) run the same
per-sample kernels of :mod:`~sixdof_id.kernels.body` and
:mod:`~sixdof_id.kernels.dot_form`, written once over the element arithmetic of
:mod:`~sixdof_id.kernels.ops`.  Importing this package imports numpy only.
Which backend a call uses is the rule of
:func:`sixdof_id.wrench.structured.select_backend` (the kernels do not choose).
"""
