"""What Python users pass is taken as numpy or Python would take it: an unaligned float64
buffer is copied, not refused; a path with an `=` in it (or any `os.PathLike`) is a path, not
inline TOML."""

import pathlib

import numpy as np
import pytest

import walker

ROOT = pathlib.Path(__file__).resolve().parents[2]
MODEL = walker.Model()
Q = np.array([[2.9, 3.4, -0.3, -0.5, 0.1], [3.0, 3.3, -0.2, -0.6, 0.05], [3.1, 3.2, -0.4, -0.4, 0.0]])
DQ = np.linspace(-1.0, 1.0, 15).reshape(3, 5)


def unaligned(a: np.ndarray) -> np.ndarray:
    """`a` as a C-contiguous float64 array one byte off an 8-byte boundary."""
    buf = bytearray(a.nbytes + 1)
    out = np.frombuffer(buf, dtype=np.float64, count=a.size, offset=1).reshape(a.shape)
    out[...] = a
    assert out.flags.c_contiguous and not out.flags.aligned
    return out


def test_an_unaligned_float64_array_is_copied_not_refused():
    for q, dq in [(Q, DQ), (Q[0], DQ[0])]:
        np.testing.assert_array_equal(MODEL.mass_matrix(unaligned(q)), MODEL.mass_matrix(q))
        np.testing.assert_array_equal(MODEL.coriolis(unaligned(q), unaligned(dq)), MODEL.coriolis(q, dq))
    # A bad value is still named, through the copy.
    bad = Q.copy()
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match=r"q\[1, 2\] is NaN"):
        MODEL.gravity(unaligned(bad))


def test_a_memmap_at_an_odd_offset_is_read(tmp_path):
    path = tmp_path / "states.bin"
    path.write_bytes(b"\0" * (Q.nbytes + 3))
    m = np.memmap(path, dtype=np.float64, mode="r+", offset=3, shape=Q.shape)
    m[...] = Q
    assert not m.flags.aligned
    np.testing.assert_array_equal(MODEL.gravity(m), MODEL.gravity(Q))


def spec_text() -> str:
    base = (ROOT / "assets" / "scenarios" / "nominal.toml").as_posix()
    return walker._walker.sweep_toml(
        {"base": base, "steps": 1, "axis": [{"field": "controller", "values": ["ctpd-sat", "ctpd"]}]}
    )


def test_a_sweep_spec_path_with_an_equals_sign_is_a_path(tmp_path):
    folder = tmp_path / "run=1"
    folder.mkdir()
    spec = folder / "spec.toml"
    spec.write_text(spec_text())
    for arg in (str(spec), spec):  # a str and an os.PathLike
        table = walker.sweep(arg, tmp_path / f"out-{type(arg).__name__}")
        assert list(table["controller"]) == ["ctpd-sat", "ctpd"]
    # A missing one is named as a file, not parsed as TOML.
    with pytest.raises(ValueError, match=r"run=1/missing\.toml: cannot read the sweep spec"):
        walker.sweep(str(folder / "missing.toml"))
    with pytest.raises(ValueError, match="cannot read the sweep spec"):
        walker.sweep(pathlib.Path("runs = 3"))  # a PathLike is never TOML
    # Inline TOML is still TOML.
    assert len(walker.sweep(spec_text(), tmp_path / "inline")) == 2
