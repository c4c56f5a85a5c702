//! Repair of arbitrary arrays: never panics, always yields a mesh passing `validate()` whose
//! maps lead back to the input, and repairing the result again changes nothing.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use meshcore::degeneracy::AreaTolerance;
use meshcore::import::{import_repair, ImportOptions};

#[derive(Debug, Arbitrary)]
struct Input {
    /// Small integer coordinates make degenerate and coplanar faces likely.
    positions: Vec<[i8; 3]>,
    nan_vertex: Option<u8>,
    faces: Vec<[i8; 3]>,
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
    let mut p: Vec<[f64; 3]> = input
        .positions
        .iter()
        .take(64)
        .map(|q| q.map(f64::from))
        .collect();
    if let Some(v) = input.nan_vertex {
        if let Some(q) = p.get_mut(usize::from(v)) {
            q[1] = f64::NAN;
        }
    }
    let faces: Vec<[i32; 3]> = input
        .faces
        .iter()
        .take(256)
        .map(|t| t.map(i32::from))
        .collect();
    let r = import_repair(&p, &faces, &opts).expect("repair accepts any soup");
    r.mesh.validate().expect("repaired mesh validates");
    assert!(r.report.after.is_clean(), "{}", r.report.after);
    let (op, of) = r.mesh.to_triangles();
    assert_eq!(op.len(), r.vertex_map.len());
    assert_eq!(of.len(), r.face_map.len());
    for (i, t) in of.iter().enumerate() {
        let src = faces[r.face_map[i] as usize];
        for k in 0..3 {
            assert_eq!(
                r.vertex_map[t[k] as usize] as i32,
                src[r.corner_map[i][k] as usize]
            );
        }
    }
    let again = import_repair(&op, &of, &opts).expect("repair accepts its own output");
    assert!(again.report.is_noop(), "{:?}", again.report);
});
