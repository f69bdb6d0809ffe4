"""Per-sample outputs of a solve as one wide table (``solve --series FILE``; INTERFACES
"Additions": one row per sample).

Columns, in this order (units SI, world components as in the JSON records):

=============================  =====================================================
``time``                       sample time, s
``interpolated``               True where the sample was interpolated between samples
``{body}.lambda1`` … ``6``     λ̄ of the hinge whose outer body is ``body`` (SPEC §5),
                               the ``multipliers`` records' ``value``; null where not valid
``{hinge}.FX`` … ``FZ``        hinge constraint force on the outer body, N; null where λ
                               is not valid
``{hinge}.MX`` … ``MZ``        ideal hinge constraint moment about the hinge point, N·m
``multiplier_residual``        relative residual of the λ solve (1)
``data_residual``              ‖Φ_q·q̈ − ζ‖ (absolute)
``data_residual_rel``          the same, relative (1)
``closing_check_rel_error``    ‖q̈_fwd − q̈‖/‖q̈‖ of the closing check (1); null if none
``phi_q_rank``                 rank of Φ_q at the sample
``multipliers_valid``          whether λ is reported at the sample
=============================  =====================================================

The format follows the file name: ``.parquet`` (pyarrow, snappy, typed; what to use for
long records) or ``.csv`` (text, numbers in shortest round-trip form, empty cells for
null).  The table is written block by block, so memory holds one block of rows beyond the
result, and atomically (``atomic.write_atomic``): a reader never sees a half-written file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: rows per written block (parquet row group, CSV batch)
BLOCK_ROWS = 65_536
SUFFIXES = (".parquet", ".csv")
RESIDUAL_COLUMNS = (
    "multiplier_residual",
    "data_residual",
    "data_residual_rel",
    "closing_check_rel_error",
    "phi_q_rank",
    "multipliers_valid",
)


def series_format(path) -> str:
    """'parquet' or 'csv' from the file name; ValueError (one sentence) otherwise."""
    suffix = Path(str(path)).suffix.lower()
    if suffix not in SUFFIXES:
        raise ValueError(
            f"{path}: --series expects a file name ending in .parquet or .csv, got "
            f"{suffix or 'no suffix'!r}"
        )
    return suffix[1:]


def column_names(robot) -> list[str]:
    """The table's columns for ``robot`` (see the module docstring)."""
    names = [b.name for b in robot.bodies]
    cols = ["time", "interpolated"]
    for j in robot.joints:
        cols += [f"{names[j.child_index]}.lambda{k}" for k in range(1, 7)]
    for j in robot.joints:
        cols += [f"{j.name}.{c}" for c in ("FX", "FY", "FZ", "MX", "MY", "MZ")]
    return cols + list(RESIDUAL_COLUMNS)


def _column(pa, values, null=None):
    """A pyarrow array over the numpy column ``values`` (float64, int64 or bool), null where
    ``null`` is True, built from its buffers: no copy of a float or int column, and none of
    ``pa.array``'s type inference (which imports pandas, 0.2 s, where it is installed)."""
    values = np.asarray(values)
    if values.dtype != bool:  # every other column: float64, or int64 for an integer one
        integer = np.issubdtype(values.dtype, np.integer)
        values = values.astype(np.int64 if integer else np.float64, copy=False)
    values = np.ascontiguousarray(values)
    n = len(values)
    if values.dtype == bool:
        kind, data = pa.bool_(), pa.py_buffer(np.packbits(values, bitorder="little"))
    else:
        kind = pa.int64() if values.dtype == np.int64 else pa.float64()
        data = pa.py_buffer(values)
    nulls = 0 if null is None else int(np.count_nonzero(null))
    validity = None
    if nulls:
        validity = pa.py_buffer(np.packbits(~np.asarray(null, bool), bitorder="little"))
    return pa.Array.from_buffers(kind, n, [validity, data], null_count=nulls)


def _block(result, i0: int, i1: int):
    """The rows i0..i1 as a pyarrow Table."""
    import pyarrow as pa

    nh = len(result.robot.joints)
    valid = np.asarray(result.lam_valid[i0:i1], bool)
    invalid = ~valid
    arrays = [
        _column(pa, np.asarray(result.times[i0:i1], float)),
        _column(pa, np.asarray(result.interpolated[i0:i1], bool)),
    ]
    lam = np.asarray(result.lam[i0:i1], float).reshape(i1 - i0, nh, 6)
    wrench = np.concatenate(
        [np.asarray(result.force[i0:i1], float), np.asarray(result.moment[i0:i1], float)], axis=2
    )
    for block in (lam, wrench):
        for j in range(nh):
            for k in range(6):
                col = np.ascontiguousarray(block[:, j, k])
                arrays.append(_column(pa, col, invalid | ~np.isfinite(col)))
    for data in (  # RESIDUAL_COLUMNS order
        result.multiplier_residual,
        result.data_residual,
        result.data_residual_rel,
        result.closing_error,
    ):
        col = np.asarray(data[i0:i1], float)
        arrays.append(_column(pa, col, ~np.isfinite(col)))
    arrays.append(_column(pa, np.asarray(result.phi_q_rank[i0:i1], np.int64)))
    arrays.append(_column(pa, valid))
    return pa.Table.from_arrays(arrays, names=column_names(result.robot))


def write_series(result, path, *, block_rows: int = BLOCK_ROWS) -> Path:
    """Write the per-sample table of ``result`` (a ``SolveResult`` that kept every
    sample) to ``path`` (.parquet or .csv), atomically.  Returns the path.

    Raises ValueError for a bad file name or a result that kept λ of the first samples
    only, ImportError (one sentence) without pyarrow.
    """
    fmt = series_format(path)
    n = len(result.times)
    if len(result.lam) < n:
        raise ValueError("this result kept λ of the first samples only; no series")
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise ImportError("--series needs pyarrow (pip install pyarrow)") from None
    from sixdof_id.io.atomic import write_atomic

    def write(fh):
        fh.flush()
        sink = fh.buffer
        writer = None
        try:
            for i0 in range(0, max(n, 1), block_rows):
                table = _block(result, i0, min(n, i0 + block_rows))
                if writer is None:
                    writer = _writer(fmt, sink, table.schema)
                writer.write_table(table)
        finally:
            if writer is not None:
                writer.close()

    target = Path(path)
    write_atomic(target, write, fsync=True)
    return target


def _writer(fmt: str, sink, schema):
    if fmt == "parquet":
        import pyarrow.parquet as pq

        # no dictionary encoding: float columns rarely repeat, and trying costs 8× the
        # write time; snappy is the cheap codec (doubles barely compress)
        return pq.ParquetWriter(sink, schema, compression="snappy", use_dictionary=False)
    import pyarrow.csv as pacsv

    return pacsv.CSVWriter(sink, schema, write_options=pacsv.WriteOptions(quoting_style="needed"))


def read_series(path):
    """The table written by :func:`write_series`, as a pyarrow Table (for tests and users)."""
    import pyarrow as pa

    if series_format(path) == "parquet":
        import pyarrow.parquet as pq

        return pq.read_table(path)
    import pyarrow.csv as pacsv

    return pacsv.read_csv(
        path,
        convert_options=pacsv.ConvertOptions(
            column_types={"interpolated": pa.bool_(), "multipliers_valid": pa.bool_()}
        ),
    )
