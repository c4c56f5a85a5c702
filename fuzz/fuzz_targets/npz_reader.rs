//! The .npy / .npz / scipy CSR / open-layout model readers on arbitrary bytes: never panic; an
//! accepted .npy holds exactly the bytes its header declares (so nothing beyond the input was
//! allocated for it), and an accepted archive writes back and reads back to the same arrays.
#![no_main]

use libfuzzer_sys::fuzz_target;
use netbridge::tensor::{npz_to_csr, read_npy_bytes, read_npz_bytes, write_npz_bytes, Compression};

fuzz_target!(|bytes: &[u8]| {
    if let Ok(a) = read_npy_bytes(bytes, "fuzz.npy") {
        assert!(a.bytes().len() <= bytes.len());
        assert_eq!(a.bytes().len(), a.len() * a.dtype().size());
    }
    if let Ok(z) = read_npz_bytes(bytes, "fuzz.npz") {
        let _ = npz_to_csr(&z);
        let _ = netbridge::model_io::model_from_npz(&z);
        let out = write_npz_bytes(&z, Compression::Stored).expect("writing to memory works");
        let back = read_npz_bytes(&out, "back.npz").expect("our own archive reads back");
        assert!(back.iter().eq(z.iter()));
    }
});
