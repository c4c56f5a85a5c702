//! OBJ parsing of arbitrary bytes: never panics; whatever parses goes through repair to a mesh
//! passing `validate()` (or is refused for a coordinate past the supported range, and only
//! then), and writing that mesh and reading it back gives the same faces.
#![no_main]

use libfuzzer_sys::fuzz_target;
use meshcore::import::{obj_to_mesh, parse_obj, write_obj, ImportError, ImportMode, ImportOptions};
use meshcore::range::check_coordinates;

fuzz_target!(|bytes: &[u8]| {
    let Ok(data) = parse_obj(bytes) else { return };
    let opts = ImportOptions::default();
    if let Ok(m) = obj_to_mesh(&data, ImportMode::Strict, &opts) {
        m.mesh.validate().expect("strict OBJ mesh validates");
    }
    match obj_to_mesh(&data, ImportMode::Repair, &opts) {
        Ok(r) => {
            r.mesh.validate().expect("repaired OBJ mesh validates");
            let mut out = Vec::new();
            write_obj(&r.mesh, &mut out).expect("writing to memory works");
            let back = parse_obj(&out).expect("our own output parses");
            let (_, faces) = r.mesh.to_triangles();
            let faces: Vec<[i64; 3]> = faces.iter().map(|t| t.map(i64::from)).collect();
            assert_eq!(back.faces, faces);
        }
        Err(
            ImportError::TexcoordOutOfRange { .. }
            | ImportError::Array(meshcore::arrays::ArrayError::TooMany { .. }),
        ) => {}
        Err(ImportError::Array(meshcore::arrays::ArrayError::Coordinate(e))) => {
            assert!(check_coordinates(&data.positions).is_err(), "{e}")
        }
        Err(e) => panic!("unexpected error: {e}"),
    }
});
