//! Inputs that differ from a mesh only by rounding: the mesh turned by
//! `k` millionths of a radian about a fixed oblique axis. The library's
//! PCA normalization turns it back, so its map is the map of the mesh up
//! to the rounding of the input; the spread of the distortion figures over
//! a few such maps is how far a figure moves on a change that is nothing
//! but rounding (step 2's greedy collapses and the optimizer's line
//! searches have near-ties that can go either way). `energy_study
//! --rotate` and `spherize-table` report it.

use glam::{DQuat, DVec3};

/// The angle of one turn, in radians.
pub const TURN: f64 = 1e-6;

/// `positions` turned by `k` times [`TURN`] about the axis (1, 2, 3)
/// through the origin (`k` = 0: a copy).
pub fn turned(positions: &[DVec3], k: u32) -> Vec<DVec3> {
    if k == 0 {
        return positions.to_vec();
    }
    let q = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), k as f64 * TURN);
    positions.iter().map(|&p| q * p).collect()
}

/// The least, median (the lower of the middle two for an even count) and
/// largest of `v`; NaN for none.
pub fn least_median_largest(mut v: Vec<f64>) -> (f64, f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    v.sort_by(f64::total_cmp);
    (v[0], v[(v.len() - 1) / 2], v[v.len() - 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_turn_moves_points_by_about_its_angle_and_keeps_lengths() {
        let p = [DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, 0.0, 2.0)];
        assert_eq!(turned(&p, 0), p.to_vec());
        let t = turned(&p, 3);
        for (a, b) in p.iter().zip(&t) {
            assert!((a.length() - b.length()).abs() < 1e-15);
            let moved = (*a - *b).length() / a.length();
            assert!(moved > 0.5e-6 && moved < 3e-6, "{moved}");
        }
    }

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(least_median_largest(vec![3.0, 1.0, 2.0]), (1.0, 2.0, 3.0));
        assert_eq!(
            least_median_largest(vec![4.0, 1.0, 3.0, 2.0]),
            (1.0, 2.0, 4.0)
        );
        assert!(least_median_largest(Vec::new()).0.is_nan());
    }
}
