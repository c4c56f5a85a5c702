//! Reading and writing tensors: `.npy`, `.npz` (including scipy's `save_npz` CSR layout).
