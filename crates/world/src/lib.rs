//! Periodic (toroidal) geometry of the 2-D world, in metres.
//!
//! The arena is the rectangle [0, W) x [0, H) with periodic boundaries
//! (docs/method.md section 1). Every distance in the system is the periodic one and
//! every direction is taken along the shortest periodic displacement. This
//! crate knows nothing about MuJoCo, robots or DDS: it is plain arithmetic
//! that the arena, the selection operators and the controllers share.

use serde::{Deserialize, Serialize};

/// A point or displacement in the plane, metres.
pub type Vec2 = [f64; 2];

/// Errors for an invalid world size.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum WorldError {
    /// A side length is not a finite positive number.
    #[error("world {axis} size must be a finite number > 0 m, got {value}")]
    BadSize {
        /// `"width"` or `"height"`.
        axis: &'static str,
        /// The rejected value.
        value: f64,
    },
}

/// The periodic world: width `W` along x and height `H` along y, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Torus {
    width: f64,
    height: f64,
}

impl Default for Torus {
    /// The method's 25 m x 25 m world.
    fn default() -> Self {
        Self {
            width: 25.0,
            height: 25.0,
        }
    }
}

impl Torus {
    /// A world of `width` x `height` metres; both must be finite and > 0.
    pub fn new(width: f64, height: f64) -> Result<Self, WorldError> {
        for (axis, value) in [("width", width), ("height", height)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(WorldError::BadSize { axis, value });
            }
        }
        Ok(Self { width, height })
    }

    /// Width W along x, metres.
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Height H along y, metres.
    pub fn height(&self) -> f64 {
        self.height
    }

    /// Whether `p` lies in [0, W) x [0, H).
    pub fn contains(&self, p: Vec2) -> bool {
        (0.0..self.width).contains(&p[0]) && (0.0..self.height).contains(&p[1])
    }

    /// The shift (multiples of W and H) that brings `p` back into the box.
    /// Zero when `p` is inside. Used to move a robot's free joint across the
    /// seam without touching its velocity.
    pub fn wrap_shift(&self, p: Vec2) -> Vec2 {
        [shift_into(p[0], self.width), shift_into(p[1], self.height)]
    }

    /// `p` mapped into [0, W) x [0, H).
    pub fn wrap(&self, p: Vec2) -> Vec2 {
        let s = self.wrap_shift(p);
        [p[0] + s[0], p[1] + s[1]]
    }

    /// Shortest periodic displacement from `from` to `to`: each component
    /// lies in [-L/2, L/2].
    pub fn displacement(&self, from: Vec2, to: Vec2) -> Vec2 {
        [
            shortest(to[0] - from[0], self.width),
            shortest(to[1] - from[1], self.height),
        ]
    }

    /// Periodic distance: sqrt(dx^2 + dy^2) with dx = min(|xi-xj|, W-|xi-xj|),
    /// dy likewise with H.
    pub fn distance(&self, a: Vec2, b: Vec2) -> f64 {
        let d = self.displacement(a, b);
        d[0].hypot(d[1])
    }

    /// Unit vector from `from` toward `to` along the shortest periodic
    /// displacement; (0, 0) when the points coincide.
    pub fn direction(&self, from: Vec2, to: Vec2) -> Vec2 {
        let d = self.displacement(from, to);
        let n = d[0].hypot(d[1]);
        if n > 0.0 {
            [d[0] / n, d[1] / n]
        } else {
            [0.0, 0.0]
        }
    }
}

/// The multiple of `len` to add to `x` so that it lands in [0, len).
fn shift_into(x: f64, len: f64) -> f64 {
    if (0.0..len).contains(&x) {
        return 0.0;
    }
    let shift = -(x / len).floor() * len;
    // Rounding can leave x + shift == len exactly (x a tiny negative number,
    // whose true image len - |x| is not representable): land on 0 instead,
    // the same point of the torus.
    if x + shift >= len { -x } else { shift }
}

/// `d` reduced to the representative of smallest magnitude modulo `len`.
fn shortest(d: f64, len: f64) -> f64 {
    let r = d - (d / len).round() * len;
    // r is in [-len/2, len/2]; keep it there despite rounding.
    r.clamp(-len / 2.0, len / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn distance_across_the_x_seam() {
        let t = Torus::default();
        assert!(close(t.distance([0.5, 10.0], [24.5, 10.0]), 1.0));
        assert_eq!(t.displacement([0.5, 10.0], [24.5, 10.0]), [-1.0, 0.0]);
        assert_eq!(t.direction([0.5, 10.0], [24.5, 10.0]), [-1.0, 0.0]);
    }

    #[test]
    fn distance_across_the_y_seam() {
        let t = Torus::default();
        assert!(close(t.distance([3.0, 24.0], [3.0, 1.0]), 2.0));
        assert_eq!(t.direction([3.0, 24.0], [3.0, 1.0]), [0.0, 1.0]);
    }

    #[test]
    fn distance_across_the_corner() {
        let t = Torus::default();
        // (24.5, 24.5) and (0.5, 0.5) are 1 m apart along x and y.
        assert!(close(t.distance([24.5, 24.5], [0.5, 0.5]), 2f64.sqrt()));
        let d = t.direction([24.5, 24.5], [0.5, 0.5]);
        assert!(close(d[0], 0.5f64.sqrt()) && close(d[1], 0.5f64.sqrt()));
    }

    #[test]
    fn distance_is_never_more_than_half_the_diagonal() {
        let t = Torus::new(25.0, 10.0).expect("valid size");
        let max = 12.5f64.hypot(5.0);
        for i in 0..50 {
            for j in 0..50 {
                let a = [i as f64 * 0.5, j as f64 * 0.2];
                let b = [24.9 - j as f64 * 0.4, i as f64 * 0.19];
                let d = t.distance(a, b);
                assert!(d <= max + 1e-9, "{a:?} {b:?} {d}");
                assert!(close(d, t.distance(b, a)));
            }
        }
    }

    #[test]
    fn half_way_is_the_same_either_way() {
        let t = Torus::default();
        assert!(close(t.distance([0.0, 0.0], [12.5, 0.0]), 12.5));
    }

    #[test]
    fn wrap_maps_into_the_box() {
        let t = Torus::default();
        assert_eq!(t.wrap([25.1, 3.0])[1], 3.0);
        assert!(close(t.wrap([25.1, 3.0])[0], 0.1));
        assert!(close(t.wrap([-0.1, -0.2])[0], 24.9));
        assert!(close(t.wrap([-0.1, -0.2])[1], 24.8));
        assert_eq!(t.wrap([25.0, 0.0]), [0.0, 0.0]);
        assert_eq!(t.wrap_shift([12.0, 12.0]), [0.0, 0.0]);
        assert_eq!(t.wrap_shift([-60.0, 80.0]), [75.0, -75.0]);
        // A tiny negative coordinate must not land on W itself.
        let w = t.wrap([-1e-18, 0.0]);
        assert!(t.contains(w), "{w:?}");
    }

    #[test]
    fn coincident_points_have_no_direction() {
        let t = Torus::default();
        assert_eq!(t.direction([1.0, 1.0], [1.0, 1.0]), [0.0, 0.0]);
    }

    #[test]
    fn bad_sizes_are_rejected() {
        assert!(matches!(
            Torus::new(0.0, 1.0),
            Err(WorldError::BadSize { axis: "width", .. })
        ));
        assert!(Torus::new(1.0, f64::NAN).is_err());
        assert!(Torus::new(f64::INFINITY, 1.0).is_err());
    }
}
