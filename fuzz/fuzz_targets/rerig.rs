//! A refinement step on arbitrary small rigs (`rig::rerig::rerig_step`) and the glTF export of
//! the result (`netbridge::avatar`): random meshes (generated or repaired soups), random bases,
//! joints, weights, regions and limits, random offsets (NaN and huge ones too) and eps. Never
//! panics; bad offsets and limits are typed errors; on `Ok` the provenance rows are non-negative
//! and sum to 1, the template is `P (T + D)`, every skin-weight row sums to 1, every clipped
//! offset is within its limit, and the exported `.glb` plays (through the `gltf` crate's
//! reader) at its rest pose onto the rest mesh.
//!
//! Work is bounded by the input: eps is raised so the estimated output stays under
//! `WORK_LIMIT` faces.
#![no_main]

// The shared mesh inputs; this target uses some of their helpers.
#[allow(dead_code)]
mod common;

use arbitrary::Arbitrary;
use common::{base_mesh, mean_edge, scale_and_stretch, Base};
use libfuzzer_sys::fuzz_target;
use rig::clip::{ClipMode, LimitGroup, OffsetLimits};
use rig::model::{Basis, HeadModel, HeadModelParts};
use rig::regressor::JointTargets;
use rig::rerig::{rerig_step, RerigError, RerigParams};
use sprs::TriMat;

const WORK_LIMIT: f64 = 2000.0;

#[derive(Debug, Arbitrary)]
struct Input {
    base: Base,
    scale_exponent: i8,
    stretch: [u8; 3],
    /// Components: identity, expression (each `% 4`).
    counts: [u8; 2],
    /// Joints `1 + k % 3`; with correctives when set.
    joints: u8,
    correctives: bool,
    /// Basis values, cycled (`/ 64` mean edges).
    basis_bytes: Vec<i8>,
    /// Offsets per vertex, cycled (`/ 16` mean edges), or one raw value somewhere.
    offsets: Vec<[i8; 3]>,
    raw_offset: Option<(u16, f64)>,
    /// Vertices of two regions: one limited, one locked.
    region_a: Vec<u16>,
    region_b: Vec<u16>,
    /// Limits in mean edges (`/ 8`), or a raw one.
    limit_a: u8,
    default_limit: u8,
    raw_limit: Option<f64>,
    norm_mode: bool,
    /// eps in mean edges (`/ 32`).
    eps: u8,
}

fuzz_target!(|input: Input| {
    let Some(mut mesh) = base_mesh(&input.base) else {
        return;
    };
    scale_and_stretch(&mut mesh, input.scale_exponent, input.stretch);
    let (positions, faces) = mesh.to_triangles();
    let n = positions.len();
    if n == 0 {
        return;
    }
    let h = mean_edge(&mesh).max(f64::MIN_POSITIVE);
    let k = 1 + usize::from(input.joints % 3);
    let (s, e) = (
        usize::from(input.counts[0] % 4),
        usize::from(input.counts[1] % 4),
    );
    let p = if input.correctives { 9 * (k - 1) } else { 0 };
    let bytes = if input.basis_bytes.is_empty() {
        vec![1i8]
    } else {
        input.basis_bytes.clone()
    };
    let mut at = 0usize;
    let mut basis = |l: usize| {
        let d: Vec<f64> = (0..3 * n * l)
            .map(|_| {
                at += 1;
                f64::from(bytes[at % bytes.len()]) / 64.0 * h
            })
            .collect();
        Basis::from_f64(n, l, d).expect("sized")
    };
    let (shape, expression, pose) = (basis(s), basis(e), basis(p));
    let mut reg = TriMat::new((k, n));
    let mut w = TriMat::new((n, k));
    for j in 0..k {
        for i in 0..3 {
            reg.add_triplet(j, (j * 7 + i * 3) % n, 1.0 / 3.0);
        }
    }
    for v in 0..n {
        if k > 1 && v % 2 == 0 {
            w.add_triplet(v, v % k, 0.75);
            w.add_triplet(v, (v + 1) % k, 0.25);
        } else {
            w.add_triplet(v, v % k, 1.0);
        }
    }
    let mut regions = std::collections::BTreeMap::new();
    let pick = |r: &[u16]| -> Vec<u32> {
        let mut x: Vec<u32> = r
            .iter()
            .take(64)
            .map(|&v| u32::from(v) % n as u32)
            .collect();
        x.sort_unstable();
        x.dedup();
        x
    };
    regions.insert("a".to_string(), pick(&input.region_a));
    regions.insert("b".to_string(), pick(&input.region_b));
    let Ok(model) = HeadModel::new(HeadModelParts {
        template: positions.clone(),
        shape_basis: shape,
        expression_basis: expression,
        pose_basis: pose,
        joint_regressor: reg.to_csr(),
        parents: (0..k).map(|j| j.checked_sub(1)).collect(),
        skin_weights: w.to_csr(),
        faces: faces.clone(),
        uvs: None,
        regions,
        eyelids: None,
    }) else {
        return;
    };
    let mut offsets: Vec<[f64; 3]> = (0..n)
        .map(|v| {
            let o = input
                .offsets
                .get(v % input.offsets.len().max(1))
                .copied()
                .unwrap_or([0; 3]);
            o.map(|x| f64::from(x) / 16.0 * h)
        })
        .collect();
    let mut bad_offset = false;
    if let Some((v, x)) = input.raw_offset {
        offsets[usize::from(v) % n][0] = x;
        bad_offset = !x.is_finite();
    }
    let limit_a = input
        .raw_limit
        .unwrap_or(f64::from(input.limit_a) / 8.0 * h);
    let bad_limit = !(limit_a.is_finite() && limit_a >= 0.0);
    let limits = OffsetLimits {
        groups: vec![
            LimitGroup {
                name: "a".into(),
                regions: vec!["a".into()],
                vertices: Vec::new(),
                limit: limit_a,
                locked: false,
            },
            LimitGroup {
                name: "b".into(),
                regions: vec!["b".into()],
                vertices: Vec::new(),
                limit: 0.0,
                locked: true,
            },
        ],
        default_limit: f64::from(input.default_limit) / 8.0 * h,
        mode: if input.norm_mode {
            ClipMode::Norm
        } else {
            ClipMode::PerAxis
        },
    };
    // eps: raise it until the deformed mesh's estimated output is bounded.
    let mut eps = (f64::from(input.eps % 64) + 1.0) / 32.0 * h;
    let deformed: Vec<[f64; 3]> = positions
        .iter()
        .zip(&offsets)
        .map(|(a, d)| [0, 1, 2].map(|i| a[i] + if d[i].is_finite() { d[i] } else { 0.0 }))
        .collect();
    let longest: Vec<f64> = faces
        .iter()
        .map(|t| {
            let q = t.map(|i| deformed[i as usize]);
            (0..3)
                .map(|c| {
                    let (a, b) = (q[c], q[(c + 1) % 3]);
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
                })
                .fold(0.0, f64::max)
        })
        .collect();
    let work: f64 = longest.iter().map(|l| (l / eps).powi(2)).sum();
    if !(work <= WORK_LIMIT) {
        if !work.is_finite() {
            return;
        }
        eps *= (work / WORK_LIMIT).sqrt() * 1.01;
    }
    let params = RerigParams {
        max_edge: eps,
        limits: limits.clone(),
        ..RerigParams::default()
    };
    let step = match rerig_step(&model, &offsets, &JointTargets::of(&model), &params) {
        Err(RerigError::Clip(_)) => {
            assert!(bad_offset || bad_limit, "offsets refused without reason");
            return;
        }
        // A correction or regressor refusal (too many splits at extreme scales) is typed.
        Err(_) => return,
        Ok(s) => s,
    };
    assert!(!bad_offset && !bad_limit, "bad offsets or limits accepted");
    let pm = &step.provenance;
    assert_eq!(pm.cols(), n);
    assert_eq!(pm.rows(), step.model.n_vertices());
    let a = limits.assign(&model);
    for (v, d) in step.clipped_offsets.iter().enumerate() {
        match limits.mode {
            ClipMode::PerAxis => assert!(d.iter().all(|x| x.abs() <= a.limit[v])),
            ClipMode::Norm => {
                assert!((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() <= a.limit[v])
            }
        }
    }
    let scale = positions
        .iter()
        .flatten()
        .fold(1.0f64, |m, x| m.max(x.abs()));
    for (i, row) in pm.to_csr().outer_iterator().enumerate() {
        let sum: f64 = row.data().iter().sum();
        assert!((sum - 1.0).abs() < 1e-9, "row {i} sums to {sum}");
        assert!(row.data().iter().all(|&x| x >= 0.0));
        let mut q = [0.0; 3];
        for (j, &x) in row.iter() {
            for c in 0..3 {
                q[c] += x * (positions[j][c] + step.clipped_offsets[j][c]);
            }
        }
        let t = step.model.template()[i];
        for c in 0..3 {
            assert!((q[c] - t[c]).abs() <= 1e-9 * scale, "template row {i}");
        }
    }
    for row in step.model.skin_weights().outer_iterator() {
        let sum: f64 = row.data().iter().sum();
        assert!((sum - 1.0).abs() < 1e-9);
    }
    // The glTF of the result plays at rest onto the rest mesh.
    let Ok(avatar) = netbridge::avatar::build_avatar(&step.model, &Default::default()) else {
        return;
    };
    let glb = avatar.to_glb().expect("serialises");
    let played = netbridge::avatar::eval::play_frame(&glb, 0).expect("plays");
    let out_scale = step
        .model
        .template()
        .iter()
        .flatten()
        .fold(1.0f64, |m, x| m.max(x.abs()));
    for (g, &v) in played.iter().zip(&avatar.vertex_map) {
        let t = step.model.template()[v as usize];
        for c in 0..3 {
            assert!(
                (g[c] - t[c]).abs() <= 1e-5 * out_scale,
                "glTF vertex off its rest position"
            );
        }
    }
});
