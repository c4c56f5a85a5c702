//! The tensor-file readers (.npy / .npz / .safetensors / scipy CSR / open-layout model) on
//! arbitrary bytes: never panic; an accepted .npy holds exactly the bytes its header declares
//! (so nothing beyond the input was allocated for it), and an accepted archive or safetensors
//! file writes back and reads back to the same arrays (and metadata).
#![no_main]

use libfuzzer_sys::fuzz_target;
use netbridge::tensor::{
    npz_to_csr, read_npy_bytes, read_npz_bytes, read_safetensors_bytes, write_npz_bytes,
    write_safetensors_bytes, Compression,
};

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
    if let Ok(t) = read_safetensors_bytes(bytes, "fuzz.safetensors") {
        for (_, a) in t.iter() {
            assert!(a.bytes().len() <= bytes.len());
            assert_eq!(a.bytes().len(), a.len() * a.dtype().size());
        }
        let out = write_safetensors_bytes(&t).expect("what was read can be written");
        let back = read_safetensors_bytes(&out, "back.safetensors").expect("reads back");
        assert_eq!(back.metadata(), t.metadata());
        for (k, a) in t.iter() {
            assert_eq!(back.get(k), Some(a), "{k}");
        }
    }
});
