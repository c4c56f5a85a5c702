//! glTF 2.0 export of an animatable head avatar: a rig (`rig::model::HeadModel`) with one
//! identity baked in, as a skinned mesh with morph targets and an optional animation.
//!
//! What the file holds:
//! - one mesh primitive: `POSITION` (the rest mesh `T + S beta`), `NORMAL` (area-weighted),
//!   `TEXCOORD_0` (the rig's per-corner UVs, `v` flipped to glTF's top-left origin; a rig vertex
//!   on a UV seam becomes one glTF vertex per distinct UV, [`GltfAvatar::vertex_map`] maps them
//!   back), `JOINTS_0` / `WEIGHTS_0` (the `max_influences` largest skin weights, at most 4,
//!   renormalised; the largest change is reported), triangle indices;
//! - morph targets, in this order: the expression components, the pose correctives (entry
//!   `(r, c)` of `R_j - I` for joints `j >= 1`, FLAME's `lrotmin` order), then the two eyelid
//!   blendshapes when the rig has them; named in `mesh.extras.targetNames`; each stored as a
//!   sparse accessor when that is smaller than the dense one;
//! - a skin: one node per joint at the rest joints of the identity (translation relative to its
//!   parent), inverse bind matrices `T(-J_k)`;
//! - a material with the base-colour texture when one is given (PNG or JPEG bytes, stored as
//!   they are);
//! - an animation when an [`Animation`] is given: per frame, every joint's rotation (the quaternion of
//!   FLAME's Rodrigues matrix), the root's translation (rest joint plus the frame's
//!   translation) and one morph-weight channel with the expression coefficients, the pose
//!   features `R - I` (unclamped) and the eyelid coefficients; linear interpolation.
//!
//! Playing the file reproduces `rig::lbs` at the frame times, up to `f32` rounding and the
//! weight pruning, with one difference: FLAME adds the eyelid blendshapes after skinning, glTF
//! applies morph targets before it, so eyelid vertices move by `(R - I)` times their eyelid
//! offset when the head is rotated while blinking.
//!
//! ```
//! use netbridge::avatar::{build_avatar, AvatarOptions};
//! let head = rig::procedural::builtin_head();
//! let avatar = build_avatar(head, &AvatarOptions::default()).unwrap();
//! let glb = avatar.to_glb().unwrap();
//! assert_eq!(&glb[..4], b"glTF");
//! assert_eq!(avatar.report.morph_targets, head.n_expression() + head.pose_basis().n_components() + 2);
//! ```

// Index loops over joints, axes and matrix entries read more clearly than iterator chains.
#![allow(clippy::needless_range_loop)]

mod animation;
mod buffer;
pub mod eval;
pub mod paint;

pub use animation::Animation;

use buffer::{Builder, ViewTarget};
use gltf::json;
use json::accessor::Type;
use json::validation::Checked;
use rig::lbs::{rodrigues, PreparedIdentity};
use rig::model::HeadModel;
use std::collections::BTreeMap;
use std::path::Path;

/// An image for the base colour.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    /// The encoded image.
    pub bytes: Vec<u8>,
    /// `image/png` or `image/jpeg`.
    pub mime_type: String,
}

impl Texture {
    /// A texture from PNG or JPEG bytes (recognised by their signature).
    pub fn from_bytes(bytes: Vec<u8>) -> Result<Self, AvatarError> {
        let mime_type = if bytes.starts_with(&[0x89, b'P', b'N', b'G']) {
            "image/png"
        } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
            "image/jpeg"
        } else {
            return Err(AvatarError::Texture(
                "not a PNG or JPEG file (by its first bytes)".into(),
            ));
        };
        Ok(Texture {
            bytes,
            mime_type: mime_type.to_string(),
        })
    }
}

/// Options of [`build_avatar`].
#[derive(Debug, Clone)]
pub struct AvatarOptions {
    /// Identity coefficients baked into the rest mesh (fewer than the model's: the rest zero).
    pub identity: Vec<f64>,
    /// Skin influences per vertex, 1 to 4.
    pub max_influences: usize,
    /// Store a morph target sparse when that is smaller.
    pub sparse_targets: bool,
    /// The base-colour texture.
    pub texture: Option<Texture>,
    /// The animation.
    pub clip: Option<Animation>,
    /// The name of the mesh, node and scene.
    pub name: String,
}

impl Default for AvatarOptions {
    fn default() -> Self {
        AvatarOptions {
            identity: Vec::new(),
            max_influences: 4,
            sparse_targets: true,
            texture: None,
            clip: None,
            name: "avatar".to_string(),
        }
    }
}

/// What the export wrote.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct AvatarReport {
    /// glTF vertices (rig vertices split along UV seams).
    pub vertices: usize,
    /// Rig vertices.
    pub rig_vertices: usize,
    /// Triangles.
    pub faces: usize,
    /// Joints.
    pub joints: usize,
    /// Morph targets.
    pub morph_targets: usize,
    /// Of those, stored sparse.
    pub sparse_targets: usize,
    /// Rig vertices with more influences than kept.
    pub pruned_vertices: usize,
    /// The largest L1 change of a vertex's skin weights by the pruning.
    pub max_weight_change: f64,
    /// Animation frames (0 without a clip).
    pub frames: usize,
    /// Bytes of the binary chunk.
    pub binary_bytes: usize,
}

/// Why an avatar could not be exported.
#[derive(Debug, thiserror::Error)]
pub enum AvatarError {
    /// The rig cannot be posed with the options (identity coefficients).
    #[error("rig: {0}")]
    Lbs(#[from] rig::lbs::LbsError),
    /// An option is out of range.
    #[error("{0}")]
    Options(String),
    /// The texture is unusable.
    #[error("texture: {0}")]
    Texture(String),
    /// The animation clip does not fit the rig.
    #[error("animation: {0}")]
    Animation(String),
    /// The JSON could not be serialised.
    #[error("glTF JSON: {0}")]
    Json(#[from] json::Error),
    /// The file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
}

/// An exported avatar: the glTF JSON, its binary chunk and the map back to the rig.
#[derive(Debug, Clone)]
pub struct GltfAvatar {
    /// The glTF document.
    pub root: json::Root,
    /// The binary buffer (4-byte aligned).
    pub bin: Vec<u8>,
    /// For every glTF vertex, the rig vertex it stands for.
    pub vertex_map: Vec<u32>,
    /// What was written.
    pub report: AvatarReport,
}

impl GltfAvatar {
    /// The `.glb` bytes.
    pub fn to_glb(&self) -> Result<Vec<u8>, AvatarError> {
        let json = self.root.to_vec()?;
        let mut json_padded = json;
        while !json_padded.len().is_multiple_of(4) {
            json_padded.push(b' ');
        }
        let glb = gltf::binary::Glb {
            header: gltf::binary::Header {
                magic: *b"glTF",
                version: 2,
                length: (12 + 8 + json_padded.len() + 8 + self.bin.len()) as u32,
            },
            json: json_padded.into(),
            bin: Some(self.bin.as_slice().into()),
        };
        glb.to_vec()
            .map_err(|e| AvatarError::Options(format!("glb: {e}")))
    }

    /// Writes `.glb`, or `.gltf` with the buffer in a `.bin` file beside it (same stem).
    pub fn write(&self, path: &Path) -> Result<(), AvatarError> {
        let io = |p: &Path| {
            let p = p.display().to_string();
            move |source| AvatarError::Io { path: p, source }
        };
        let is_gltf = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("gltf"));
        if is_gltf {
            let bin_path = path.with_extension("bin");
            let name = bin_path
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or("avatar.bin")
                .to_string();
            let mut root = self.root.clone();
            if let Some(b) = root.buffers.first_mut() {
                b.uri = Some(name);
            }
            std::fs::write(&bin_path, &self.bin).map_err(io(&bin_path))?;
            std::fs::write(path, root.to_vec_pretty()?).map_err(io(path))
        } else {
            std::fs::write(path, self.to_glb()?).map_err(io(path))
        }
    }
}

/// The glTF vertices: one per (rig vertex, UV index) in first-use order, and the triangles.
fn split_vertices(model: &HeadModel) -> (Vec<u32>, Vec<Option<u32>>, Vec<u32>) {
    let mut map = Vec::new();
    let mut uv_of = Vec::new();
    let mut tris = Vec::with_capacity(3 * model.faces().len());
    match model.uvs() {
        Some(uv) => {
            let mut index: BTreeMap<(u32, u32), u32> = BTreeMap::new();
            for (t, ft) in model.faces().iter().zip(&uv.faces) {
                for k in 0..3 {
                    let next = map.len() as u32;
                    let id = *index.entry((t[k], ft[k])).or_insert_with(|| {
                        map.push(t[k]);
                        uv_of.push(Some(ft[k]));
                        next
                    });
                    tris.push(id);
                }
            }
        }
        None => {
            map = (0..model.n_vertices() as u32).collect();
            uv_of = vec![None; map.len()];
            tris = model.faces().iter().flatten().copied().collect();
        }
    }
    (map, uv_of, tris)
}

/// Area-weighted unit vertex normals in f32; a vertex in no face gets +y.
fn normals(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Result<Vec<[f32; 3]>, AvatarError> {
    let n = meshcore::ops::vertex_normals(positions, faces, meshcore::ops::NormalWeighting::Area)
        .map_err(|e| AvatarError::Options(format!("rest mesh: {e}")))?;
    Ok(n.iter()
        .map(|v| {
            if v.iter().all(|x| x.is_finite()) && *v != [0.0; 3] {
                v.map(|x| x as f32)
            } else {
                [0.0, 1.0, 0.0]
            }
        })
        .collect())
}

/// The `k` largest weights of every rig vertex, renormalised: (joints, weights) padded with
/// zeros, the number of pruned vertices and the largest L1 change.
fn top_weights(model: &HeadModel, k: usize) -> (Vec<[u16; 4]>, Vec<[f32; 4]>, usize, f64) {
    let w = model.skin_weights();
    let mut joints = Vec::with_capacity(model.n_vertices());
    let mut weights = Vec::with_capacity(model.n_vertices());
    let (mut pruned, mut worst) = (0, 0.0f64);
    for row in w.outer_iterator() {
        let mut e: Vec<(usize, f64)> = row
            .iter()
            .map(|(j, &x)| (j, x))
            .filter(|e| e.1 > 0.0)
            .collect();
        e.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        let total: f64 = e.iter().map(|x| x.1).sum();
        let kept: f64 = e.iter().take(k).map(|x| x.1).sum();
        if e.len() > k {
            pruned += 1;
            // L1 distance between the full row and the renormalised kept row.
            let s = kept.max(f64::MIN_POSITIVE);
            let mut d = 0.0;
            for (i, x) in e.iter().enumerate() {
                d += if i < k {
                    (x.1 / total - x.1 / s).abs()
                } else {
                    x.1 / total
                };
            }
            worst = worst.max(d);
        }
        let mut j4 = [0u16; 4];
        let mut w4 = [0.0f32; 4];
        // Weights in f32; the largest absorbs the rounding so the four sum to 1 as closely as
        // f32 allows. A weight that rounds to zero keeps joint 0 (glTF viewers and the validator
        // expect unused slots as joint 0, weight 0).
        let n = e.len().min(k);
        for (slot, x) in e.iter().take(n).enumerate() {
            w4[slot] = (x.1 / kept) as f32;
            j4[slot] = if w4[slot] > 0.0 { x.0 as u16 } else { 0 };
        }
        if n > 0 {
            w4[0] = 1.0 - w4[1..].iter().sum::<f32>();
        }
        joints.push(j4);
        weights.push(w4);
    }
    (joints, weights, pruned, worst)
}

/// Joint names: FLAME's for a five-joint rig, `joint_<k>` otherwise.
fn joint_names(k: usize) -> Vec<String> {
    if k == rig::procedural::JOINT_NAMES.len() {
        rig::procedural::JOINT_NAMES
            .iter()
            .map(|s| s.to_string())
            .collect()
    } else {
        (0..k).map(|i| format!("joint_{i}")).collect()
    }
}

/// The names of the morph targets, in file order.
pub fn target_names(model: &HeadModel) -> Vec<String> {
    let mut names: Vec<String> = (0..model.n_expression())
        .map(|l| {
            if model.n_expression() == rig::procedural::EXPRESSION_NAMES.len() {
                format!("expression_{}", rig::procedural::EXPRESSION_NAMES[l])
            } else {
                format!("expression_{l}")
            }
        })
        .collect();
    if model.has_pose_correctives() {
        let jn = joint_names(model.n_joints());
        for j in 1..model.n_joints() {
            for r in 0..3 {
                for c in 0..3 {
                    names.push(format!("pose_{}_{r}{c}", jn[j]));
                }
            }
        }
    }
    if model.eyelids().is_some() {
        names.push("eyelid_left".into());
        names.push("eyelid_right".into());
    }
    names
}

/// Builds the glTF of `model` (see the module docs).
pub fn build_avatar(model: &HeadModel, options: &AvatarOptions) -> Result<GltfAvatar, AvatarError> {
    check_options(model, options)?;
    let id = PreparedIdentity::new(model, &options.identity)?;
    let shaped: Vec<[f64; 3]> = id
        .shaped()
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let rest_joints: Vec<[f64; 3]> = id
        .shaped_joints()
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let (map, uv_of, tris) = split_vertices(model);
    let nv = map.len();
    let mut b = Builder::new(concat!("meshlam ", env!("CARGO_PKG_VERSION")));
    let (attributes, pruned, worst) =
        vertex_attributes(&mut b, model, options, &map, &uv_of, &shaped)?;
    let indices = b.accessor(&tris, Type::Scalar, ViewTarget::Indices, None);
    let (targets, sparse_count) = morph_targets(&mut b, model, options, &map);
    let names = target_names(model);
    let material = options
        .texture
        .as_ref()
        .map(|t| texture_material(&mut b, t));
    let extras = serde_json::value::to_raw_value(&serde_json::json!({ "targetNames": names }))
        .map_err(|e| AvatarError::Options(e.to_string()))?;
    let n_targets = targets.len();
    let mesh = b.root.push(json::Mesh {
        extensions: None,
        extras: Some(extras),
        name: Some(options.name.clone()),
        primitives: vec![json::mesh::Primitive {
            attributes,
            extensions: None,
            extras: Default::default(),
            indices: Some(indices),
            material,
            mode: Checked::Valid(json::mesh::Mode::Triangles),
            targets: if n_targets > 0 { Some(targets) } else { None },
        }],
        weights: if n_targets > 0 {
            Some(vec![0.0; n_targets])
        } else {
            None
        },
    });

    let k = model.n_joints();
    let (first_node, mesh_node) = skeleton(&mut b, model, options, &rest_joints, mesh);

    // Animation.
    let mut frames = 0;
    if let Some(clip) = &options.clip {
        frames = clip.frames.len();
        animation::write_animation(
            &mut b,
            model,
            clip,
            &rest_joints,
            first_node,
            mesh_node,
            n_targets,
        )?;
    }
    let (root, bin) = b.finish();
    let report = AvatarReport {
        vertices: nv,
        rig_vertices: model.n_vertices(),
        faces: model.faces().len(),
        joints: k,
        morph_targets: n_targets,
        sparse_targets: sparse_count,
        pruned_vertices: pruned,
        max_weight_change: worst,
        frames,
        binary_bytes: bin.len(),
    };
    Ok(GltfAvatar {
        root,
        bin,
        vertex_map: map,
        report,
    })
}

/// Refuses options the export cannot write.
fn check_options(model: &HeadModel, options: &AvatarOptions) -> Result<(), AvatarError> {
    if !(1..=4).contains(&options.max_influences) {
        return Err(AvatarError::Options(format!(
            "max_influences must be 1 to 4, got {}",
            options.max_influences
        )));
    }
    if model.n_joints() > u16::MAX as usize {
        return Err(AvatarError::Options(format!(
            "{} joints: too many for JOINTS_0",
            model.n_joints()
        )));
    }
    Ok(())
}

/// The glTF vertex attributes (positions, normals, UVs, joints and weights) of the rig split at
/// its UV seams (`map`: glTF vertex -> rig vertex, `uv_of`: its UV); also the pruned vertex
/// count and the largest weight change of the pruning.
fn vertex_attributes(
    b: &mut Builder,
    model: &HeadModel,
    options: &AvatarOptions,
    map: &[u32],
    uv_of: &[Option<u32>],
    shaped: &[[f64; 3]],
) -> Result<(Attributes, usize, f64), AvatarError> {
    let pos: Vec<f32> = map
        .iter()
        .flat_map(|&v| shaped[v as usize].map(|x| x as f32))
        .collect();
    let position = b.accessor(&pos, Type::Vec3, ViewTarget::Vertices, Some(&pos));
    let rig_normals = normals(shaped, model.faces())?;
    let nrm: Vec<f32> = map.iter().flat_map(|&v| rig_normals[v as usize]).collect();
    let normal = b.accessor(&nrm, Type::Vec3, ViewTarget::Vertices, None);
    let mut attributes = BTreeMap::new();
    attributes.insert(Checked::Valid(json::mesh::Semantic::Positions), position);
    attributes.insert(Checked::Valid(json::mesh::Semantic::Normals), normal);
    if let Some(uv) = model.uvs() {
        let tc: Vec<f32> = uv_of
            .iter()
            .flat_map(|u| {
                let c = uv.coords[u.unwrap_or(0) as usize];
                [c[0] as f32, (1.0 - c[1]) as f32]
            })
            .collect();
        let texcoord = b.accessor(&tc, Type::Vec2, ViewTarget::Vertices, None);
        attributes.insert(Checked::Valid(json::mesh::Semantic::TexCoords(0)), texcoord);
    }
    let (j4, w4, pruned, worst) = top_weights(model, options.max_influences);
    let wv: Vec<f32> = map.iter().flat_map(|&v| w4[v as usize]).collect();
    let weights = b.accessor(&wv, Type::Vec4, ViewTarget::Vertices, None);
    let joints = if model.n_joints() <= 256 {
        let jv: Vec<u8> = map
            .iter()
            .flat_map(|&v| j4[v as usize].map(|j| j as u8))
            .collect();
        b.accessor(&jv, Type::Vec4, ViewTarget::Vertices, None)
    } else {
        let jv: Vec<u16> = map.iter().flat_map(|&v| j4[v as usize]).collect();
        b.accessor(&jv, Type::Vec4, ViewTarget::Vertices, None)
    };
    attributes.insert(Checked::Valid(json::mesh::Semantic::Joints(0)), joints);
    attributes.insert(Checked::Valid(json::mesh::Semantic::Weights(0)), weights);
    Ok((attributes, pruned, worst))
}

/// The attributes of a glTF primitive.
type Attributes = BTreeMap<Checked<json::mesh::Semantic>, json::Index<json::Accessor>>;

/// The morph targets (expression, pose correctives, eyelids) over the glTF vertices, sparse
/// where smaller when the options allow; also how many are sparse.
fn morph_targets(
    b: &mut Builder,
    model: &HeadModel,
    options: &AvatarOptions,
    map: &[u32],
) -> (Vec<json::mesh::MorphTarget>, usize) {
    let nv = map.len();
    let mut columns: Vec<Box<dyn Fn(usize) -> [f64; 3]>> = Vec::new();
    let e = model.expression_basis();
    for l in 0..model.n_expression() {
        columns.push(Box::new(move |v| {
            [e.get(v, 0, l), e.get(v, 1, l), e.get(v, 2, l)]
        }));
    }
    let p = model.pose_basis();
    for l in 0..p.n_components() {
        columns.push(Box::new(move |v| {
            [p.get(v, 0, l), p.get(v, 1, l), p.get(v, 2, l)]
        }));
    }
    if let Some(lids) = model.eyelids() {
        columns.push(Box::new(move |v| lids.left[v]));
        columns.push(Box::new(move |v| lids.right[v]));
    }
    let mut targets = Vec::with_capacity(columns.len());
    let mut sparse_count = 0;
    for col in &columns {
        let per_rig: Vec<[f32; 3]> = (0..model.n_vertices())
            .map(|v| col(v).map(|x| x as f32))
            .collect();
        let mut nz: Vec<u32> = (0..nv as u32)
            .filter(|&i| per_rig[map[i as usize] as usize] != [0.0; 3])
            .collect();
        if nz.is_empty() {
            // glTF requires at least one sparse entry: an all-zero target stores vertex 0's zero.
            nz.push(0);
        }
        let index_bytes = if nv <= u16::MAX as usize + 1 { 2 } else { 4 };
        let acc = if options.sparse_targets && nz.len() * (12 + index_bytes) < nv * 12 {
            sparse_count += 1;
            let vals: Vec<f32> = nz
                .iter()
                .flat_map(|&i| per_rig[map[i as usize] as usize])
                .collect();
            b.sparse_vec3(nv, &nz, &vals)
        } else {
            let vals: Vec<f32> = map.iter().flat_map(|&v| per_rig[v as usize]).collect();
            b.accessor(&vals, Type::Vec3, ViewTarget::Vertices, Some(&vals))
        };
        targets.push(json::mesh::MorphTarget {
            positions: Some(acc),
            normals: None,
            tangents: None,
        });
    }
    (targets, sparse_count)
}

/// The material with `texture` as base colour.
fn texture_material(b: &mut Builder, t: &Texture) -> json::Index<json::Material> {
    let view = b.view(&t.bytes, ViewTarget::None);
    let image = b.root.push(json::Image {
        buffer_view: Some(view),
        mime_type: Some(json::image::MimeType(t.mime_type.clone())),
        name: Some("base_color".into()),
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    let sampler = b.root.push(json::texture::Sampler {
        mag_filter: Some(Checked::Valid(json::texture::MagFilter::Linear)),
        min_filter: Some(Checked::Valid(json::texture::MinFilter::LinearMipmapLinear)),
        ..Default::default()
    });
    let texture = b.root.push(json::Texture {
        name: None,
        sampler: Some(sampler),
        source: image,
        extensions: None,
        extras: Default::default(),
    });
    b.root.push(json::Material {
        name: Some("skin".into()),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_texture: Some(json::texture::Info {
                index: texture,
                tex_coord: 0,
                extensions: None,
                extras: Default::default(),
            }),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(0.8),
            ..Default::default()
        },
        ..Default::default()
    })
}

/// The joint nodes at the rest joints, the skin with its inverse bind matrices, the mesh node
/// and the scene; returns the first joint node and the mesh node.
fn skeleton(
    b: &mut Builder,
    model: &HeadModel,
    options: &AvatarOptions,
    rest_joints: &[[f64; 3]],
    mesh: json::Index<json::Mesh>,
) -> (u32, json::Index<json::Node>) {
    let k = model.n_joints();
    let jn = joint_names(k);
    let first_node = b.root.nodes.len() as u32;
    for j in 0..k {
        let t = match model.parents()[j] {
            Some(p) => [0, 1, 2].map(|a| (rest_joints[j][a] - rest_joints[p][a]) as f32),
            None => rest_joints[j].map(|x| x as f32),
        };
        b.root.push(json::Node {
            name: Some(jn[j].clone()),
            translation: Some(t),
            ..Default::default()
        });
    }
    let joint_index = |j: usize| json::Index::<json::Node>::new(first_node + j as u32);
    for j in 0..k {
        let children: Vec<_> = (0..k)
            .filter(|&c| model.parents()[c] == Some(j))
            .map(joint_index)
            .collect();
        if !children.is_empty() {
            b.root.nodes[first_node as usize + j].children = Some(children);
        }
    }
    let ibm: Vec<f32> = rest_joints
        .iter()
        .flat_map(|jp| {
            let mut m = [0.0f32; 16];
            m[0] = 1.0;
            m[5] = 1.0;
            m[10] = 1.0;
            m[15] = 1.0;
            m[12] = -jp[0] as f32;
            m[13] = -jp[1] as f32;
            m[14] = -jp[2] as f32;
            m
        })
        .collect();
    let ibm_acc = b.accessor(&ibm, Type::Mat4, ViewTarget::None, None);
    let roots: Vec<usize> = (0..k).filter(|&j| model.parents()[j].is_none()).collect();
    let skin = b.root.push(json::Skin {
        extensions: None,
        extras: Default::default(),
        inverse_bind_matrices: Some(ibm_acc),
        joints: (0..k).map(joint_index).collect(),
        name: Some("skeleton".into()),
        skeleton: roots.first().map(|&r| joint_index(r)),
    });
    let mesh_node = b.root.push(json::Node {
        name: Some(options.name.clone()),
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });
    let mut scene_nodes: Vec<_> = roots.iter().map(|&r| joint_index(r)).collect();
    scene_nodes.push(mesh_node);
    let scene = b.root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: Some(options.name.clone()),
        nodes: scene_nodes,
    });
    b.root.scene = Some(scene);

    (first_node, mesh_node)
}

/// The morph weights of one frame in target order: expression coefficients (padded), pose
/// features `R_j - I` for `j >= 1` (when the rig has correctives), eyelids (when it has them).
pub fn frame_weights(model: &HeadModel, frame: &rig::lbs::Frame) -> Vec<f32> {
    let mut w: Vec<f32> = (0..model.n_expression())
        .map(|l| frame.expression.get(l).copied().unwrap_or(0.0) as f32)
        .collect();
    if model.has_pose_correctives() {
        for j in 1..model.n_joints() {
            let r = match frame.pose.get(3 * j..3 * j + 3) {
                Some(r) => rodrigues([r[0], r[1], r[2]]),
                None => rodrigues([0.0; 3]),
            };
            for a in 0..3 {
                for c in 0..3 {
                    w.push((r[(a, c)] - if a == c { 1.0 } else { 0.0 }) as f32);
                }
            }
        }
    }
    if model.eyelids().is_some() {
        w.push(frame.eyelids[0] as f32);
        w.push(frame.eyelids[1] as f32);
    }
    w
}
