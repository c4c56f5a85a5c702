//! Random edit sequences (split / flip / collapse / delete / compact) on generated meshes:
//! every edit either succeeds or is refused with the mesh unchanged, and `validate()` holds
//! after each one.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use meshcore::{generate, EdgeId, EditError, FaceId, HalfedgeId, Mesh};

#[derive(Debug, Arbitrary)]
enum Base {
    Grid(u8, u8),
    Icosphere(u8),
    Torus(u8, u8),
    Multi(u8),
}

#[derive(Debug, Arbitrary)]
enum Op {
    Split(u16, u8),
    Flip(u16),
    Collapse(u16, u8),
    Delete(u16),
    Compact,
}

#[derive(Debug, Arbitrary)]
struct Input {
    base: Base,
    ops: Vec<Op>,
}

fn pick<T>(items: Vec<T>, k: u16) -> Option<T> {
    let n = items.len();
    (n > 0)
        .then(|| items.into_iter().nth(k as usize % n))
        .flatten()
}

fuzz_target!(|input: Input| {
    let (v, f) = match input.base {
        Base::Grid(a, b) => generate::grid(1 + a as usize % 8, 1 + b as usize % 8),
        Base::Icosphere(l) => generate::icosphere(l as u32 % 3),
        Base::Torus(a, b) => generate::torus(3 + a as usize % 5, 3 + b as usize % 5),
        Base::Multi(n) => generate::concat(
            &[
                generate::grid(1 + n as usize % 4, 2),
                generate::icosphere(0),
            ],
            5.0,
        ),
    };
    let mut m = Mesh::from_triangles(v, &f).expect("generated meshes are valid");
    for op in input.ops.iter().take(200) {
        let before = format!("{m:?}");
        let r: Result<(), EditError> = match *op {
            Op::Split(k, t) => match pick(m.edges().collect::<Vec<EdgeId>>(), k) {
                Some(e) => m.split_edge(e, t as f64 / 255.0).map(|_| ()),
                None => Ok(()),
            },
            Op::Flip(k) => match pick(m.edges().collect::<Vec<EdgeId>>(), k) {
                Some(e) => m.flip_edge(e),
                None => Ok(()),
            },
            Op::Collapse(k, t) => match pick(m.halfedges().collect::<Vec<HalfedgeId>>(), k) {
                Some(h) => m.collapse_edge_at(h, t as f64 / 255.0).map(|_| ()),
                None => Ok(()),
            },
            Op::Delete(k) => match pick(m.faces().collect::<Vec<FaceId>>(), k) {
                Some(f) => m.delete_face(f),
                None => Ok(()),
            },
            Op::Compact => {
                m.compact();
                Ok(())
            }
        };
        if r.is_err() {
            assert_eq!(
                format!("{m:?}"),
                before,
                "a refused edit changed the mesh: {op:?}"
            );
        }
        if let Err(e) = m.validate() {
            panic!("after {op:?}: {e}");
        }
    }
});
