"""The binding layer keeps NumPy's row-major layout intact (NumPy is row-major, nalgebra is
column-major; the bindings move flat row-major buffers and must not transpose)."""

import numpy as np
import pytest

from schuler import _core


def test_rows_survive_round_trip() -> None:
    x = np.arange(12.0).reshape(4, 3)
    np.testing.assert_array_equal(_core._double_rows(x), 2.0 * x)


def test_wrong_width_is_refused_with_argument_name() -> None:
    with pytest.raises(ValueError, match=r"`x` must have shape \(n, 3\), got \(4, 2\)"):
        _core._double_rows(np.zeros((4, 2)))


def test_fortran_ordered_input_is_refused_not_read_by_columns() -> None:
    # Regression: slice2 once read a Fortran-ordered (4, 3) array column by column.
    with pytest.raises(ValueError, match="C-contiguous"):
        _core._double_rows(np.asfortranarray(np.arange(12.0).reshape(4, 3)))
