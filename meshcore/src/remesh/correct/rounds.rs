//! The correction's repair rounds: split passes alternating with fold and tiny-face repair
//! passes, each examining only the faces the edits before it touched, and the check of which
//! faces are left invalid after them.

use super::state::State;
use super::{CorrectionParams, CorrectionReport};
use crate::handles::FaceId;

impl State {
    /// Rounds of split / fold / tiny passes until nothing changes. The faces examined are
    /// `initial` plus every face an edit touched. In the first round with a reference, a face
    /// that a fold repair of the same pass has already touched is left to the next round (which
    /// examines everything the pass touched) unless its source face had an invalid face in
    /// `initial`: repairs then do not chase the effects of the repairs before them within one
    /// pass. Every other face is checked: a face cut by midpoint splits from a face that is
    /// not folded keeps its orientation only in exact arithmetic, and where the reference
    /// triangle is degenerate (the fuzzer found a repair that made a face over three collinear
    /// reference points) the sub-faces' signs are rounding noise.
    /// The first split pass looks at the edges of `refine_seed` only (all edges when `None`),
    /// later ones at the edges of the faces touched since the pass before. Returns the faces
    /// touched after the last split pass.
    pub(super) fn rounds(
        &mut self,
        params: &CorrectionParams,
        min_area: f64,
        report: &mut CorrectionReport,
        initial: Vec<FaceId>,
        refine_seed: Option<Vec<FaceId>>,
    ) -> Vec<FaceId> {
        let suspect: Option<Vec<bool>> = self.reference.as_ref().map(|_| {
            let mut s = vec![false; self.src_face.iter().max().map_or(0, |&m| m as usize + 1)];
            for f in &initial {
                if let Some(x) = s.get_mut(self.src_face[f.index()] as usize) {
                    *x = true;
                }
            }
            s
        });
        let mut carry = initial;
        let mut seed = refine_seed;
        for round in 0..params.max_rounds.max(1) {
            report.rounds += 1;
            report.locked_long_edges = self.mark_pinned(params.max_edge);
            let (s, f) = self.refine(params.max_edge, min_area, seed.as_deref());
            report.splits += s;
            report.refine_flips += f;
            let mut candidates = self.take_touched();
            candidates.append(&mut carry);
            let defer = suspect.as_ref().filter(|_| round == 0);
            let repairs;
            (repairs, carry) = self.repair_pass(candidates, min_area, params, defer, report);
            seed = Some(carry.clone());
            if repairs == 0 {
                break;
            }
        }
        carry
    }

    /// One pass of fold repairs then tiny-face repairs over `candidates` (the tiny-face pass
    /// also looks at what the fold repairs touched); `defer` as in [`State::fix_folds`].
    /// Returns the number of repairs and every face either pass touched.
    fn repair_pass(
        &mut self,
        mut candidates: Vec<FaceId>,
        min_area: f64,
        params: &CorrectionParams,
        defer: Option<&Vec<bool>>,
        report: &mut CorrectionReport,
    ) -> (usize, Vec<FaceId>) {
        let (by_flip, by_collapse) = self.fix_folds(&candidates, min_area, params.max_edge, defer);
        report.folds_fixed_by_flip += by_flip;
        report.folds_fixed_by_collapse += by_collapse;
        let fixed = self.take_touched();
        candidates.extend(fixed.iter().copied());
        let tiny = self.remove_tiny(&candidates, min_area, params.max_edge);
        report.removed_faces += tiny;
        for f in fixed {
            self.touch(f);
        }
        (by_flip + by_collapse + tiny, self.take_touched())
    }

    /// Repairs the folded and tiny faces among `invalid` (and what the repairs touch) before
    /// anything is split, a few passes at most; returns the faces still invalid. A folded face
    /// split first would leave every sub-face folded, each repaired on its own, and each repair
    /// (a collapse) lengthens edges the next split pass cuts again.
    pub(super) fn repair_before_splits(
        &mut self,
        params: &CorrectionParams,
        min_area: f64,
        report: &mut CorrectionReport,
        invalid: Vec<FaceId>,
    ) -> Vec<FaceId> {
        let mut examined = invalid.clone();
        let mut candidates = invalid;
        for _ in 0..params.max_rounds.max(1) {
            // What the pass touched is examined in the next one.
            let repairs;
            (repairs, candidates) = self.repair_pass(candidates, min_area, params, None, report);
            examined.extend_from_slice(&candidates);
            if repairs == 0 {
                break;
            }
        }
        // The rounds examine every face still invalid again (and report what they cannot fix).
        self.unresolved.clear();
        if self.reference.is_none() {
            return self.invalid_faces(min_area);
        }
        // With a reference only the faces examined or touched here can be invalid (see
        // `invalid_faces_since_rounds`).
        examined.sort_unstable();
        examined.dedup();
        examined.retain(|&f| self.mesh.is_valid_face(f) && self.is_invalid(f, min_area));
        debug_assert_eq!(examined, self.invalid_faces(min_area));
        examined
    }

    /// The faces that are folded or tiny after [`State::rounds`] and a split pass, in slot
    /// order; `carry` is what `rounds` returned. With a reference, whether a face is folded or
    /// tiny depends on its own vertices only, so a face that passed a check and was not touched
    /// since still passes: only the faces the repairs could not fix, `carry` and the faces
    /// touched since are checked. Without one, a fold is judged against the neighbours, which
    /// edits nearby change: every face is checked.
    pub(super) fn invalid_faces_since_rounds(
        &mut self,
        min_area: f64,
        carry: &[FaceId],
    ) -> Vec<FaceId> {
        if self.reference.is_none() {
            self.unresolved.clear();
            return self.invalid_faces(min_area);
        }
        let mut faces = std::mem::take(&mut self.unresolved);
        faces.extend_from_slice(carry);
        faces.extend_from_slice(self.touched_faces());
        faces.sort_unstable();
        faces.dedup();
        faces.retain(|&f| self.mesh.is_valid_face(f) && self.is_invalid(f, min_area));
        debug_assert_eq!(faces, self.invalid_faces(min_area));
        faces
    }
}
