//! The restricted unpickler on arbitrary bytes: never panics, and whatever it accepts is bounded
//! by the input (every array payload was present in the input; the result's array bytes stay
//! within the documented bound of 4 x input + 1 MiB). The FLAME mapping then never panics either.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rig::pickle::{unpickle, Value};

fn array_bytes(v: &Value) -> usize {
    match v {
        Value::Array(a) => a.data.len(),
        Value::List(x) | Value::Tuple(x) | Value::Set(x) => x.iter().map(array_bytes).sum(),
        Value::Dict(items) => items
            .iter()
            .map(|(k, v)| array_bytes(k) + array_bytes(v))
            .sum(),
        Value::Object { state, .. } => array_bytes(state),
        Value::Sparse(m) => m.data.len() * 8,
        _ => 0,
    }
}

fuzz_target!(|bytes: &[u8]| {
    let Ok(v) = unpickle(bytes) else { return };
    assert!(array_bytes(&v) <= 4 * bytes.len() + (1 << 20));
    let _ = rig::flame::flame_parts(&v, &Default::default());
    let _ = rig::flame::regions_from_masks(&v, 100);
});
