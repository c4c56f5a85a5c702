//! Strict import: clean input keeps its numbering, every defect class is refused.

use super::*;
use crate::handles::FaceId;

#[test]
fn strict_accepts_clean_input_keeping_numbering() {
    let (p, f) = tetrahedron();
    let m = import_strict(&p, &f, &opts()).unwrap();
    for (i, t) in f.iter().enumerate() {
        assert_eq!(
            m.face_vertices(FaceId(i as u32)).map(|v| v.index() as u32),
            *t
        );
    }
}

#[test]
fn strict_refuses_each_defect_class() {
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ];
    let cases: [&[[i64; 3]]; 5] = [
        &[[0, 1, 2], [2, 1, 3], [0, 1, 4]],
        &[[0, 1, 2], [1, 2, 3]],
        &[[0, 1, 2]],
        &[[0, 1, 2], [2, 1, 0], [2, 1, 3]],
        &[[0, 1, 1], [2, 1, 3]],
    ];
    for f in cases {
        assert!(
            matches!(import_strict(&p, f, &opts()), Err(ImportError::Defects(_))),
            "{f:?}"
        );
    }
}
