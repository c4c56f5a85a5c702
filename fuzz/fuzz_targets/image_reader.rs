//! Fuzz target: PNG / JPEG bytes of any kind decode to an image with finite values in [0, 1]
//! and the sizes it states, or a typed error; never a panic or an allocation beyond the limits.
#![no_main]

use libfuzzer_sys::fuzz_target;
use netbridge::image_io::decode_image;

fuzz_target!(|data: &[u8]| {
    if let Ok(img) = decode_image(data, "fuzz") {
        assert_eq!(img.data.len(), img.width * img.height * img.channels);
        assert!(img
            .data
            .iter()
            .all(|x| x.is_finite() && (0.0..=1.0).contains(x)));
    }
});
