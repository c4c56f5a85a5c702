//! Part-aware clipping of a per-vertex offset field (the paper's per-region limits).
//!
//! A network predicts one offset per template vertex; before the template is deformed, every
//! offset is clipped to the limit of the vertex's part. Parts are [`LimitGroup`]s of the model's
//! named regions; a vertex in several groups takes the smallest limit, a vertex in none the
//! [`OffsetLimits::default_limit`] (the face). [`OffsetLimits::meshlam`] holds the paper's
//! values: hair (`scalp`) 0.08, neck (`neck`, `boundary`) 0.02, face 0.003, eyeballs and eyelids
//! 0 (model units, metres). Groups marked `locked` (the eyeballs by default) are also handed to
//! the topology correction as locked vertices, so they are never remeshed.
//!
//! Clipping is per axis by default (each coordinate clamped to `[-limit, limit]`), or of the
//! offset's length ([`ClipMode::Norm`]). The [`ClipReport`] counts the clipped vertices per group.
//!
//! ```
//! use rig::clip::{clip_offsets, OffsetLimits};
//! let head = rig::procedural::builtin_head();
//! let offsets = vec![[0.0, 0.05, 0.0]; head.n_vertices()];
//! let clipped = clip_offsets(head, &offsets, &OffsetLimits::meshlam()).unwrap();
//! let scalp = head.region("scalp").unwrap()[0] as usize;
//! assert_eq!(clipped.offsets[scalp], [0.0, 0.05, 0.0]); // under the hair limit
//! let eye = head.region("left_eyeball").unwrap()[0] as usize;
//! assert_eq!(clipped.offsets[eye], [0.0; 3]);
//! assert!(clipped.locked[eye]);
//! ```

use crate::model::HeadModel;
use meshcore::vector::norm;

/// How an offset is brought under its limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ClipMode {
    /// Each coordinate clamped to `[-limit, limit]` (the plain reading of "clipping").
    #[default]
    PerAxis,
    /// The offset scaled down to length `limit` when longer.
    Norm,
}

/// A named part of the head: the union of some regions, with its limit.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitGroup {
    /// The part's name, used in reports (`hair`, `neck`, `eyes`, ...).
    pub name: String,
    /// The model regions that make up the part (regions the model lacks are skipped).
    pub regions: Vec<String>,
    /// Vertices of the part given by index, besides its regions (for models without regions).
    pub vertices: Vec<u32>,
    /// The largest offset allowed, model units (non-negative).
    pub limit: f64,
    /// Whether the part's vertices are locked in the topology correction.
    pub locked: bool,
}

/// The per-part limits of [`clip_offsets`].
#[derive(Debug, Clone, PartialEq)]
pub struct OffsetLimits {
    /// The parts, each a set of regions with a limit.
    pub groups: Vec<LimitGroup>,
    /// The limit of a vertex in no group (the face).
    pub default_limit: f64,
    /// Per-axis or length clipping.
    pub mode: ClipMode,
}

impl OffsetLimits {
    /// The paper's limits on FLAME's region names: `hair` = `scalp` 0.08, `neck` = `neck` and
    /// `boundary` 0.02, `eyes` = `left_eyeball` and `right_eyeball` 0 (locked), `eyelids` 0; every
    /// other vertex (the face) 0.003. Per-axis clipping.
    pub fn meshlam() -> Self {
        let group = |name: &str, regions: &[&str], limit: f64, locked: bool| LimitGroup {
            name: name.to_string(),
            regions: regions.iter().map(|r| r.to_string()).collect(),
            vertices: Vec::new(),
            limit,
            locked,
        };
        OffsetLimits {
            groups: vec![
                group("hair", &["scalp"], 0.08, false),
                group("neck", &["neck", "boundary"], 0.02, false),
                group("eyes", &["left_eyeball", "right_eyeball"], 0.0, true),
                group("eyelids", &["eyelids"], 0.0, false),
            ],
            default_limit: 0.003,
            mode: ClipMode::PerAxis,
        }
    }

    /// One limit for every vertex, no parts and nothing locked: what a model without regions
    /// gets when the user asks for it explicitly.
    ///
    /// ```
    /// let l = rig::clip::OffsetLimits::uniform(0.05);
    /// assert!(l.groups.is_empty());
    /// assert_eq!(l.default_limit, 0.05);
    /// ```
    pub fn uniform(limit: f64) -> Self {
        OffsetLimits {
            groups: Vec::new(),
            default_limit: limit,
            mode: ClipMode::PerAxis,
        }
    }

    /// The name reported for vertices in no group.
    pub const DEFAULT_GROUP: &'static str = "face";

    /// Checks the limits against `model`: every vertex index in range, and parts that name
    /// regions only on a model that has regions (on one without, every vertex would silently
    /// fall to [`Self::default_limit`]).
    pub fn check_model(&self, model: &HeadModel) -> Result<(), ClipError> {
        let n = model.n_vertices();
        for g in &self.groups {
            if let Some(&v) = g.vertices.iter().find(|&&v| v as usize >= n) {
                return Err(ClipError::VertexOutOfRange {
                    group: g.name.clone(),
                    vertex: v as usize,
                    vertices: n,
                });
            }
        }
        let names_regions = self.groups.iter().any(|g| !g.regions.is_empty());
        if names_regions && model.regions().is_empty() {
            return Err(ClipError::NoRegions {
                default_limit: self.default_limit,
            });
        }
        Ok(())
    }

    /// Checks that every limit is finite and non-negative.
    pub fn check(&self) -> Result<(), ClipError> {
        let bad = |name: &str, limit: f64| ClipError::InvalidLimit {
            group: name.to_string(),
            limit,
        };
        if !(self.default_limit.is_finite() && self.default_limit >= 0.0) {
            return Err(bad(Self::DEFAULT_GROUP, self.default_limit));
        }
        for g in &self.groups {
            if !(g.limit.is_finite() && g.limit >= 0.0) {
                return Err(bad(&g.name, g.limit));
            }
        }
        Ok(())
    }

    /// Per vertex of `model`: its limit, the index of the group that set it (`None`: the
    /// default), and whether it is locked (in any locked group).
    pub fn assign(&self, model: &HeadModel) -> Assignment {
        let n = model.n_vertices();
        let mut limit = vec![self.default_limit; n];
        let mut group: Vec<Option<usize>> = vec![None; n];
        let mut locked = vec![false; n];
        for (gi, g) in self.groups.iter().enumerate() {
            let from_regions = g.regions.iter().filter_map(|r| model.region(r));
            for vs in from_regions.chain(std::iter::once(g.vertices.as_slice())) {
                for &v in vs {
                    let v = v as usize;
                    if v >= n {
                        continue;
                    }
                    if g.locked {
                        locked[v] = true;
                    }
                    // The smallest limit wins; among equal limits the first group.
                    if group[v].is_none() || g.limit < limit[v] {
                        limit[v] = g.limit;
                        group[v] = Some(gi);
                    }
                }
            }
        }
        Assignment {
            limit,
            group,
            locked,
        }
    }
}

impl Default for OffsetLimits {
    fn default() -> Self {
        Self::meshlam()
    }
}

/// The part of every vertex, as [`OffsetLimits::assign`] computes it.
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment {
    /// The limit of each vertex.
    pub limit: Vec<f64>,
    /// The group that set it (`None`: the default limit).
    pub group: Vec<Option<usize>>,
    /// Whether each vertex is locked.
    pub locked: Vec<bool>,
}

/// What clipping did to one part.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct GroupClipReport {
    /// The part's name ([`OffsetLimits::DEFAULT_GROUP`] for vertices in no group).
    pub name: String,
    /// Its limit.
    pub limit: f64,
    /// Vertices in the part.
    pub vertices: usize,
    /// Vertices whose offset was changed by clipping.
    pub clipped: usize,
    /// The longest offset (Euclidean length) given to a clipped vertex, before clipping; 0 when
    /// none was clipped.
    pub max_clipped_input: f64,
    /// The longest change clipping made to one offset.
    pub max_removed: f64,
}

/// What [`clip_offsets`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct ClipReport {
    /// One entry per group, in the order of [`OffsetLimits::groups`], then the default part.
    pub groups: Vec<GroupClipReport>,
    /// Vertices clipped, over all parts.
    pub clipped: usize,
    /// Locked vertices.
    pub locked: usize,
}

/// A part where clipping changed more than a given fraction of the vertices
/// ([`ClipReport::warnings`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ClipWarning {
    /// The part's name.
    pub part: String,
    /// Its limit.
    pub limit: f64,
    /// Vertices clipped.
    pub clipped: usize,
    /// Vertices in the part.
    pub vertices: usize,
    /// The longest offset given to a clipped vertex, before clipping.
    pub max_input: f64,
}

impl std::fmt::Display for ClipWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "part {:?}: {} of {} vertices clipped at {} (largest offset given {:.4})",
            self.part, self.clipped, self.vertices, self.limit, self.max_input
        )
    }
}

impl ClipReport {
    /// The parts where more than `fraction` of the vertices were clipped (`0.01`: more than
    /// 1 %), in report order.
    ///
    /// ```
    /// use rig::clip::{clip_offsets, OffsetLimits};
    /// let head = rig::procedural::builtin_head();
    /// let d = vec![[0.0, 0.01, 0.0]; head.n_vertices()];
    /// let r = clip_offsets(head, &d, &OffsetLimits::meshlam()).unwrap().report;
    /// let parts: Vec<String> = r.warnings(0.01).into_iter().map(|w| w.part).collect();
    /// assert!(parts.contains(&"face".to_string()) && !parts.contains(&"hair".to_string()));
    /// ```
    pub fn warnings(&self, fraction: f64) -> Vec<ClipWarning> {
        self.groups
            .iter()
            .filter(|g| g.clipped > 0 && g.clipped as f64 > fraction * g.vertices as f64)
            .map(|g| ClipWarning {
                part: g.name.clone(),
                limit: g.limit,
                clipped: g.clipped,
                vertices: g.vertices,
                max_input: g.max_clipped_input,
            })
            .collect()
    }
}

/// Clipped offsets, the lock flags for the correction and the report.
#[derive(Debug, Clone, PartialEq)]
pub struct ClippedOffsets {
    /// The offsets actually applied, one per vertex.
    pub offsets: Vec<[f64; 3]>,
    /// Per vertex, whether it is locked (in a locked group).
    pub locked: Vec<bool>,
    /// What was clipped.
    pub report: ClipReport,
}

/// Why an offset field could not be clipped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClipError {
    /// The field has another number of rows than the model has vertices.
    #[error("the offsets have {found} rows, the model has {expected} vertices")]
    Length {
        /// The model's vertex count.
        expected: usize,
        /// The rows given.
        found: usize,
    },
    /// An offset is NaN or infinite.
    #[error("offset of vertex {vertex} is not finite")]
    NonFinite {
        /// The vertex.
        vertex: usize,
    },
    /// The limits name regions but the model has none (a FLAME file without its masks).
    #[error(
        "the model has no part regions, so every vertex would be clipped at the face limit \
         {default_limit}: give the model's regions (FLAME_masks.pkl), limits that name vertex \
         sets, or one uniform limit"
    )]
    NoRegions {
        /// The limit every vertex would get.
        default_limit: f64,
    },
    /// A part names a vertex the model does not have.
    #[error("part {group:?} names vertex {vertex}, the model has {vertices} vertices")]
    VertexOutOfRange {
        /// The part.
        group: String,
        /// The vertex.
        vertex: usize,
        /// The model's vertex count.
        vertices: usize,
    },
    /// A limit is negative or not finite.
    #[error("limit of group {group:?} is {limit}; limits must be finite and non-negative")]
    InvalidLimit {
        /// The group.
        group: String,
        /// Its limit.
        limit: f64,
    },
}

/// Clips `offsets` (one per vertex of `model`, `f32` or `f64`) to the limits of their parts.
///
/// The result never exceeds a vertex's limit: per axis, `|d_a| <= limit` for every coordinate;
/// by length, `|d| <= limit` (a scaled offset may round to a length a few ulps over the limit,
/// so the scale is nudged down until it does not). Offsets under their limit are returned
/// unchanged, bit for bit.
pub fn clip_offsets<T: Copy + Into<f64>>(
    model: &HeadModel,
    offsets: &[[T; 3]],
    limits: &OffsetLimits,
) -> Result<ClippedOffsets, ClipError> {
    let n = model.n_vertices();
    if offsets.len() != n {
        return Err(ClipError::Length {
            expected: n,
            found: offsets.len(),
        });
    }
    limits.check()?;
    limits.check_model(model)?;
    let a = limits.assign(model);
    let n_groups = limits.groups.len() + 1;
    let mut reports: Vec<GroupClipReport> = limits
        .groups
        .iter()
        .map(|g| (g.name.clone(), g.limit))
        .chain(std::iter::once((
            OffsetLimits::DEFAULT_GROUP.to_string(),
            limits.default_limit,
        )))
        .map(|(name, limit)| GroupClipReport {
            name,
            limit,
            vertices: 0,
            clipped: 0,
            max_clipped_input: 0.0,
            max_removed: 0.0,
        })
        .collect();
    let mut out = Vec::with_capacity(n);
    for (v, d) in offsets.iter().enumerate() {
        let d: [f64; 3] = [d[0].into(), d[1].into(), d[2].into()];
        if !d.iter().all(|x| x.is_finite()) {
            return Err(ClipError::NonFinite { vertex: v });
        }
        let limit = a.limit[v];
        let c = match limits.mode {
            ClipMode::PerAxis => d.map(|x| x.clamp(-limit, limit)),
            ClipMode::Norm => {
                let len = norm(d);
                if len <= limit {
                    d
                } else {
                    let mut s = limit / len;
                    let mut c = d.map(|x| x * s);
                    while norm(c) > limit && s > 0.0 {
                        s = f64::from_bits(s.to_bits() - 1);
                        c = d.map(|x| x * s);
                    }
                    c
                }
            }
        };
        let r = &mut reports[a.group[v].unwrap_or(n_groups - 1)];
        r.vertices += 1;
        if c != d {
            r.clipped += 1;
            r.max_clipped_input = r.max_clipped_input.max(norm(d));
            r.max_removed = r
                .max_removed
                .max(norm([d[0] - c[0], d[1] - c[1], d[2] - c[2]]));
        }
        out.push(c);
    }
    let clipped = reports.iter().map(|r| r.clipped).sum();
    let locked = a.locked.iter().filter(|&&l| l).count();
    Ok(ClippedOffsets {
        offsets: out,
        locked: a.locked,
        report: ClipReport {
            groups: reports,
            clipped,
            locked,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural::builtin_head;

    fn region(name: &str) -> Vec<usize> {
        builtin_head()
            .region(name)
            .unwrap()
            .iter()
            .map(|&v| v as usize)
            .collect()
    }

    fn without_regions() -> HeadModel {
        let mut parts = builtin_head().parts().clone();
        parts.regions.clear();
        HeadModel::new(parts).unwrap()
    }

    #[test]
    fn a_model_without_regions_is_refused_unless_the_limits_need_none() {
        let m = without_regions();
        let d = vec![[0.0, 0.05, 0.0]; m.n_vertices()];
        let e = clip_offsets(&m, &d, &OffsetLimits::meshlam()).unwrap_err();
        assert_eq!(
            e,
            ClipError::NoRegions {
                default_limit: 0.003
            }
        );
        assert!(e.to_string().contains("no part regions"), "{e}");
        // One uniform limit: nothing is refused, every vertex is in the default part.
        let c = clip_offsets(&m, &d, &OffsetLimits::uniform(0.08)).unwrap();
        assert_eq!(c.offsets, d);
        assert_eq!(c.report.groups.len(), 1);
        assert_eq!(c.report.groups[0].vertices, m.n_vertices());
        // Parts given as vertex sets work without regions.
        let mut limits = OffsetLimits::uniform(0.003);
        limits.groups.push(LimitGroup {
            name: "hair".into(),
            regions: Vec::new(),
            vertices: vec![0, 1, 2],
            limit: 0.08,
            locked: false,
        });
        let c = clip_offsets(&m, &d, &limits).unwrap();
        assert_eq!(c.offsets[1], [0.0, 0.05, 0.0]);
        assert_eq!(c.offsets[3], [0.0, 0.003, 0.0]);
        assert_eq!(c.report.groups[0].vertices, 3);
        limits.groups[0].vertices.push(m.n_vertices() as u32);
        assert!(matches!(
            clip_offsets(&m, &d, &limits),
            Err(ClipError::VertexOutOfRange { vertex, .. }) if vertex == m.n_vertices()
        ));
    }

    #[test]
    fn warnings_name_the_parts_clipped_past_the_fraction() {
        let head = builtin_head();
        let n = head.n_vertices();
        let hair = region("scalp");
        // 6 cm everywhere: the face (3 mm) and the neck (2 cm) clip, the hair (8 cm) does not.
        let d = vec![[0.0, 0.06, 0.0]; n];
        let r = clip_offsets(head, &d, &OffsetLimits::meshlam())
            .unwrap()
            .report;
        let w = r.warnings(0.01);
        let parts: Vec<&str> = w.iter().map(|w| w.part.as_str()).collect();
        assert!(
            parts.contains(&"face") && parts.contains(&"neck"),
            "{parts:?}"
        );
        assert!(!parts.contains(&"hair"), "{parts:?}");
        for x in &w {
            assert!(x.clipped as f64 > 0.01 * x.vertices as f64);
            assert!((x.max_input - 0.06).abs() < 1e-12);
            assert!(x.to_string().contains(&x.part));
        }
        // One hair vertex over its limit is under 1 % of the part: no warning for it.
        let mut d = vec![[0.0; 3]; n];
        d[hair[0]] = [0.0, 0.1, 0.0];
        let r = clip_offsets(head, &d, &OffsetLimits::meshlam())
            .unwrap()
            .report;
        assert_eq!(r.groups[0].clipped, 1);
        assert!(r.warnings(0.01).is_empty());
        assert_eq!(r.warnings(0.0).len(), 1);
    }

    #[test]
    fn every_vertex_stays_within_its_parts_smallest_limit() {
        let head = builtin_head();
        let n = head.n_vertices();
        let offsets: Vec<[f32; 3]> = (0..n)
            .map(|v| {
                let t = v as f32 * 0.37;
                [0.2 * t.sin(), -0.15 * t.cos(), 0.1 * (2.0 * t).sin()]
            })
            .collect();
        for mode in [ClipMode::PerAxis, ClipMode::Norm] {
            let limits = OffsetLimits {
                mode,
                ..OffsetLimits::meshlam()
            };
            let c = clip_offsets(head, &offsets, &limits).unwrap();
            let a = limits.assign(head);
            for v in 0..n {
                let d = c.offsets[v];
                match mode {
                    ClipMode::PerAxis => assert!(d.iter().all(|x| x.abs() <= a.limit[v])),
                    ClipMode::Norm => assert!(norm(d) <= a.limit[v], "{v}: {}", norm(d)),
                }
            }
            for v in region("left_eyeball")
                .into_iter()
                .chain(region("right_eyeball"))
                .chain(region("eyelids"))
            {
                assert_eq!(c.offsets[v], [0.0; 3]);
            }
            for v in region("scalp") {
                assert_eq!(a.limit[v], 0.08);
            }
            // Neck and boundary take 0.02 even where the scalp region overlaps them.
            for v in region("neck").into_iter().chain(region("boundary")) {
                assert!(a.limit[v] <= 0.02);
            }
            let total: usize = c.report.groups.iter().map(|g| g.vertices).sum();
            assert_eq!(total, n);
            assert!(c.report.clipped > 0);
            let face = c.report.groups.last().unwrap();
            assert_eq!(face.name, "face");
            assert!(face.max_clipped_input > face.limit);
        }
    }

    #[test]
    fn offsets_under_their_limit_are_kept_bit_for_bit() {
        let head = builtin_head();
        let d = vec![[0.001, -0.002, 0.0025]; head.n_vertices()];
        let c = clip_offsets(head, &d, &OffsetLimits::meshlam()).unwrap();
        let a = OffsetLimits::meshlam().assign(head);
        for v in 0..head.n_vertices() {
            if a.limit[v] >= 0.003 {
                assert_eq!(c.offsets[v], d[v]);
            }
        }
        // Only the eyes and eyelids (limit 0) were clipped.
        let zero: usize = c
            .report
            .groups
            .iter()
            .filter(|g| g.limit == 0.0)
            .map(|g| g.vertices)
            .sum();
        assert_eq!(c.report.clipped, zero);
    }

    #[test]
    fn a_vertex_in_two_groups_takes_the_smaller_limit() {
        let head = builtin_head();
        let scalp = region("scalp");
        let mut limits = OffsetLimits::meshlam();
        limits.groups.push(LimitGroup {
            name: "tight".into(),
            regions: vec!["scalp".into()],
            vertices: Vec::new(),
            limit: 0.01,
            locked: false,
        });
        let a = limits.assign(head);
        assert!(scalp.iter().all(|&v| a.limit[v] == 0.01));
        assert!(scalp.iter().all(|&v| a.group[v] == Some(4)));
        // Unknown regions are skipped.
        limits.groups[0].regions.push("no_such_region".into());
        assert_eq!(limits.assign(head).limit, a.limit);
    }

    #[test]
    fn bad_input_is_a_typed_error_naming_the_element() {
        let head = builtin_head();
        let n = head.n_vertices();
        let short = vec![[0.0f64; 3]; n - 1];
        assert_eq!(
            clip_offsets(head, &short, &OffsetLimits::meshlam()),
            Err(ClipError::Length {
                expected: n,
                found: n - 1
            })
        );
        let mut nan = vec![[0.0f64; 3]; n];
        nan[17][2] = f64::NAN;
        assert_eq!(
            clip_offsets(head, &nan, &OffsetLimits::meshlam()),
            Err(ClipError::NonFinite { vertex: 17 })
        );
        let mut limits = OffsetLimits::meshlam();
        limits.groups[1].limit = -1.0;
        assert!(matches!(
            clip_offsets(head, &vec![[0.0f64; 3]; n], &limits),
            Err(ClipError::InvalidLimit { group, .. }) if group == "neck"
        ));
    }
}
