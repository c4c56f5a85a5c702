//! Shape checks of the procedural head's construction: the lips meet at rest, the ears stand off
//! the skull with a rim, a hollow and a lobe, at a person's size and place.

use super::build::{self, layout, Built, Side, Tag};
use super::ear::{EAR_K, EAR_M};
use super::surface::V3;

fn built() -> Built {
    build::build()
}

/// Lip-line vertex `j` of the mouth patch.
fn lip_line(b: &Built) -> Vec<V3> {
    let mut out = vec![V3::zeros(); layout::MOUTH_M];
    for (p, t) in b.pos.iter().zip(&b.tag) {
        if let Tag::MouthPatch { ring: 0, j } = *t {
            out[j] = *p;
        }
    }
    out
}

#[test]
fn lips_meet_at_rest_but_stay_apart() {
    let b = built();
    let lip = lip_line(&b);
    let m = layout::MOUTH_M;
    let mut widest: f64 = 0.0;
    for j in 1..m / 2 {
        // Upper vertex j faces lower vertex m - j (same x).
        let (u, l) = (lip[j], lip[m - j]);
        assert!((u.x - l.x).abs() < 1e-12, "pair {j} not aligned");
        let gap = (u - l).norm();
        assert!(u.y > l.y, "pair {j}: upper lip below the lower");
        widest = widest.max(gap);
    }
    // A slit under half a millimetre, still open (a boundary the jaw can part).
    println!("widest lip slit at rest: {:.3} mm", widest * 1e3);
    assert!(widest < 0.0005 && widest > 0.0001, "widest slit {widest}");
}

#[test]
fn lips_have_volume_in_profile() {
    // Seen from the side on the midline, both lips bulge forward of the skin above and below.
    let b = built();
    let front = |y: f64| b.surface.project_front(0.0, y).z;
    let (my, upper, lower) = (layout::MOUTH_C[1], front(-0.04), front(-0.052));
    assert!(upper > front(-0.028) + 0.004, "upper lip {upper}");
    assert!(lower > front(-0.066) + 0.004, "lower lip {lower}");
    assert!(front(my) < upper.min(lower), "the lips meet in a crease");
}

/// Ear vertices of one side: positions by ring.
fn ear_rings(b: &Built, side: Side) -> Vec<Vec<V3>> {
    let mut rings = vec![vec![V3::zeros(); EAR_M]; EAR_K + 1];
    for (p, t) in b.pos.iter().zip(&b.tag) {
        if let Tag::Ear { side: s, ring, j } = *t
            && s == side
        {
            rings[ring][j] = *p;
        }
    }
    // The canal is a single vertex.
    rings[EAR_K].truncate(1);
    rings
}

#[test]
fn ears_have_a_persons_size_and_place() {
    let b = built();
    for side in [Side::Left, Side::Right] {
        let all: Vec<V3> = ear_rings(&b, side).into_iter().flatten().collect();
        let lo = all.iter().map(|p| p.y).fold(f64::MAX, f64::min);
        let hi = all.iter().map(|p| p.y).fold(f64::MIN, f64::max);
        println!(
            "ear {side:?}: y from {lo:.4} to {hi:.4} m, height {:.1} mm",
            (hi - lo) * 1e3
        );
        assert!((0.055..0.07).contains(&(hi - lo)), "ear height {}", hi - lo);
        // Between the brow and the base of the nose.
        assert!((0.03..0.05).contains(&hi), "ear top {hi}");
        assert!((-0.035..-0.015).contains(&lo), "ear bottom {lo}");
        // Behind the jaw joint, on its own side.
        let front = all.iter().map(|p| p.z).fold(f64::MIN, f64::max);
        assert!(front < layout::JAW[2], "ear front {front}");
        assert!(all.iter().all(|p| side.sign() * p.x > 0.05));
    }
}

#[test]
fn ears_have_a_rim_standing_off_the_skull_a_hollow_and_a_lobe() {
    let b = built();
    for side in [Side::Left, Side::Right] {
        let s = side.sign();
        let rings = ear_rings(&b, side);
        let lift = |p: &V3| s * (p.x - b.surface.project_side(s, p.y, p.z).x);
        // Ring 0 sits on the skull; the rim stands well off it all round the back.
        assert!(rings[0].iter().all(|p| lift(p).abs() < 1e-9));
        let rim_lift: Vec<f64> = rings[5].iter().map(lift).collect();
        assert!(rim_lift.iter().all(|&h| h > 0.001));
        let back = rim_lift.iter().copied().fold(f64::MIN, f64::max);
        println!(
            "ear {side:?}: rim stands off the skull by up to {:.1} mm",
            back * 1e3
        );
        assert!(back > 0.012, "rim stands off at most {back}");
        // The concha: the canal lies deeper than the antihelix in every direction.
        let canal = rings[EAR_K][0];
        for j in 0..EAR_M {
            assert!(s * rings[10][j].x > s * canal.x + 0.002, "direction {j}");
        }
        // The lobe hangs below the canal by about a third of the ear's height.
        let lowest = rings[5].iter().map(|p| p.y).fold(f64::MAX, f64::min);
        assert!(canal.y - lowest > 0.018, "lobe {}", canal.y - lowest);
    }
}

#[test]
fn the_ears_are_mirror_images() {
    let b = built();
    let (l, r) = (ear_rings(&b, Side::Left), ear_rings(&b, Side::Right));
    for (a, c) in l.iter().flatten().zip(r.iter().flatten()) {
        assert!((a.x + c.x).abs() < 1e-9 && (a.y - c.y).abs() < 1e-12 && (a.z - c.z).abs() < 1e-12);
    }
}
