"""Writes the raw `.npy` seeds of fuzz/seeds/npz (for npz_fast_path's header check, which
reads the input as one `.npy` payload first). Run from fuzz/seeds: python3 make_npy_seeds.py
(numpy only). The outputs are committed.
"""
import numpy as np

np.save("npz/npy_f4_68x2.npy", (np.arange(136, dtype=np.float32) * 0.5).reshape(68, 2))
np.save("npz/npy_f8_scalar.npy", np.float64(-12.5))
np.save("npz/npy_i4_fortran_2x3.npy", np.asfortranarray(np.arange(6, dtype=np.int32).reshape(2, 3)))
np.save("npz/npy_be_f8_3.npy", np.array([1.5, -60.0, 2.5], dtype=">f8"))

# A header numpy does not write: 'descr' twice. np.load takes the last ('<f4').
header = b"{'descr': '<i4', 'fortran_order': False, 'shape': (2,), 'descr': '<f4', }"
header += b" " * (63 - (10 + len(header)) % 64) + b"\n"
data = np.array([1.5, -2.0], dtype="<f4").tobytes()
with open("npz/npy_descr_twice.npy", "wb") as f:
    f.write(b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header + data)
assert np.load("npz/npy_descr_twice.npy").tolist() == [1.5, -2.0]
