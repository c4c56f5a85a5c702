//! Strict import of arbitrary arrays: never panics; it succeeds exactly when `inspect` finds no
//! defect, and then the mesh passes `validate()` with the input numbering.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use meshcore::degeneracy::AreaTolerance;
use meshcore::import::{import_strict, inspect, ImportError, ImportOptions};

#[derive(Debug, Arbitrary)]
enum Faces {
    Small(Vec<[i8; 3]>),
    U32(Vec<[u32; 3]>),
    I64(Vec<[i64; 3]>),
}

#[derive(Debug, Arbitrary)]
struct Input {
    positions: Vec<[f32; 3]>,
    faces: Faces,
    tolerance: u8,
}

fuzz_target!(|input: Input| {
    // Even bytes: an absolute tolerance (0 is exactly zero area); 1 the default relative
    // one; other odd bytes a relative one up to 0.25.
    let opts = ImportOptions {
        area_tolerance: match input.tolerance {
            t if t % 2 == 0 => AreaTolerance::Absolute(f64::from(t) / 128.0),
            1 => AreaTolerance::default(),
            t => AreaTolerance::Relative(f64::from(t) / 1024.0),
        },
    };
    let p = &input.positions[..input.positions.len().min(64)];
    let faces: Vec<[i64; 3]> = match &input.faces {
        Faces::Small(f) => f.iter().take(256).map(|t| t.map(i64::from)).collect(),
        Faces::U32(f) => f.iter().take(256).map(|t| t.map(i64::from)).collect(),
        Faces::I64(f) => f.iter().take(256).copied().collect(),
    };
    let report = inspect(p, &faces, &opts).expect("sizes and options are valid");
    match import_strict(p, &faces, &opts) {
        Ok(mesh) => {
            assert!(report.is_clean());
            mesh.validate().expect("strict mesh validates");
            assert_eq!(mesh.n_faces(), faces.len());
            assert_eq!(mesh.n_vertices(), p.len());
        }
        Err(ImportError::Defects(r)) => {
            assert!(!r.is_clean());
            assert_eq!(*r, report);
        }
        Err(e) => panic!("unexpected error: {e}"),
    }
});
