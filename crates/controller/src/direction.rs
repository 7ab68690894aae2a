//! The frame in which the 2 direction inputs are given (docs/method.md section 5).
//!
//! Convention, the same as the `arena` crate's: *yaw* is the rotation of the
//! robot's core body about the world z axis, in radians, zero when the body
//! axes are the world axes. The body's x axis then points along
//! (cos yaw, sin yaw) and its y axis along (-sin yaw, cos yaw) in the world
//! plane.

use serde::{Deserialize, Serialize};

/// In which frame a planar direction vector reaches the controller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DirectionFrame {
    /// The robot's own planar frame: components along the core body's x
    /// and y axes, so "ahead" reads the same whatever way the robot faces.
    Heading,
    /// The world frame: the vector as it is. The default (docs/method.md section 5:
    /// the paper's formulas and both reference implementations).
    #[default]
    World,
}

/// The direction input for a robot of yaw `yaw` (rad) given the world-frame
/// vector `world_vec`.
///
/// [`DirectionFrame::World`] passes the vector through;
/// [`DirectionFrame::Heading`] rotates it by -yaw, giving its components
/// along the core body's x axis (cos yaw, sin yaw) and y axis
/// (-sin yaw, cos yaw). The length is kept in both frames.
pub fn direction_input(world_vec: [f64; 2], yaw: f64, frame: DirectionFrame) -> [f64; 2] {
    match frame {
        DirectionFrame::World => world_vec,
        DirectionFrame::Heading => {
            let (s, c) = yaw.sin_cos();
            let [x, y] = world_vec;
            [c * x + s * y, -s * x + c * y]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn close(a: [f64; 2], b: [f64; 2]) -> bool {
        (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12
    }

    #[test]
    fn world_frame_passes_through() {
        for yaw in [-2.0, 0.0, 1.3] {
            assert_eq!(
                direction_input([0.3, -0.7], yaw, DirectionFrame::World),
                [0.3, -0.7]
            );
        }
    }

    #[test]
    fn heading_frame_at_zero_yaw_is_the_world_frame() {
        assert!(close(
            direction_input([0.3, -0.7], 0.0, DirectionFrame::Heading),
            [0.3, -0.7]
        ));
    }

    #[test]
    fn heading_frame_rotates_by_minus_yaw() {
        // Facing +y (yaw pi/2): a target along +y is straight ahead (body
        // +x), one along +x is to the right (body -y).
        let h = DirectionFrame::Heading;
        assert!(close(direction_input([0.0, 1.0], FRAC_PI_2, h), [1.0, 0.0]));
        assert!(close(
            direction_input([1.0, 0.0], FRAC_PI_2, h),
            [0.0, -1.0]
        ));
        // Facing -x: +x is straight behind.
        assert!(close(direction_input([1.0, 0.0], PI, h), [-1.0, 0.0]));
    }

    #[test]
    fn heading_components_are_projections_on_body_axes() {
        let (v, yaw) = ([0.6, -0.8], 0.9f64);
        let bx = [yaw.cos(), yaw.sin()];
        let by = [-yaw.sin(), yaw.cos()];
        let d = direction_input(v, yaw, DirectionFrame::Heading);
        assert!(close(
            d,
            [v[0] * bx[0] + v[1] * bx[1], v[0] * by[0] + v[1] * by[1]]
        ));
        assert!(((d[0].hypot(d[1])) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn serde_names_and_default() {
        assert_eq!(DirectionFrame::default(), DirectionFrame::World);
        let parse = |s: &str| serde_json::from_str::<DirectionFrame>(s);
        assert_eq!(parse("\"heading\"").ok(), Some(DirectionFrame::Heading));
        assert_eq!(parse("\"world\"").ok(), Some(DirectionFrame::World));
        assert!(parse("\"Heading\"").is_err());
        assert_eq!(
            serde_json::to_string(&DirectionFrame::World)
                .ok()
                .as_deref(),
            Some("\"world\"")
        );
    }
}
