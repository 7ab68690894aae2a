//! The ARIEL gecko template (assets/gecko.xml) and its per-robot copies.

use crate::error::ArenaError;

/// The standalone single-gecko MJCF shipped in `assets/`.
pub const GECKO_MJCF: &str = include_str!("../../../assets/gecko.xml");

/// Number of actuated hinges of the gecko.
pub const N_JOINTS: usize = 8;

/// Joint (and actuator) names in ARIEL's actuator order, which is the order
/// of every per-robot target and joint-angle slice in this crate.
pub const JOINT_NAMES: [&str; N_JOINTS] = [
    "neck",
    "spine",
    "fl_leg",
    "fl_flipper",
    "fr_leg",
    "fr_flipper",
    "bl_leg",
    "br_leg",
];

/// Name of the core body and of its free joint inside one robot.
pub(crate) const CORE_BODY: &str = "core";
pub(crate) const ROOT_JOINT: &str = "root";

/// Where the core box's centre sits in the core body's frame, (x, y) m:
/// 0.10 m along the body's long axis (+y, toward the head); its z offset
/// is 0.
pub const CORE_GEOM_OFFSET: [f64; 2] = [0.0, 0.10];

/// Height of the core body origin at spawn, metres: the model's lowest
/// point (the bottoms of the core and of every brick, 0.10 m below it) then
/// sits 0.01 m above the floor.
pub const SPAWN_HEIGHT: f64 = 0.11;

/// The robot and actuator fragments of the gecko MJCF, ready to be copied
/// once per robot with a name prefix.
#[derive(Debug, Clone)]
pub struct GeckoTemplate {
    body: String,
    actuators: String,
    header: String,
}

fn between<'a>(
    text: &'a str,
    begin: &str,
    end: &str,
) -> Result<(usize, &'a str, usize), ArenaError> {
    let start = text
        .find(begin)
        .ok_or_else(|| ArenaError::Template(format!("marker `{begin}` not found")))?;
    let inner_start = start + begin.len();
    let len = text[inner_start..]
        .find(end)
        .ok_or_else(|| ArenaError::Template(format!("marker `{end}` not found")))?;
    Ok((
        start,
        &text[inner_start..inner_start + len],
        inner_start + len + end.len(),
    ))
}

impl GeckoTemplate {
    /// Parse the template from an MJCF text with the `robot:begin/end` and
    /// `actuators:begin/end` markers (see assets/gecko.xml).
    pub fn parse(mjcf: &str) -> Result<Self, ArenaError> {
        let (robot_start, body, _) = between(mjcf, "<!-- robot:begin -->", "<!-- robot:end -->")?;
        let (_, actuators, _) =
            between(mjcf, "<!-- actuators:begin -->", "<!-- actuators:end -->")?;
        let mujoco_tag = mjcf
            .find("<mujoco")
            .ok_or_else(|| ArenaError::Template("no <mujoco> element".into()))?;
        let header_end = mjcf[..robot_start]
            .find("<worldbody>")
            .ok_or_else(|| ArenaError::Template("no <worldbody> before the robot".into()))?;
        // Everything of the template's world except the robot: compiler,
        // option, visual settings. The floor and light are written by the
        // arena so that their size can follow the world.
        let header = mjcf[mujoco_tag..header_end].replacen(
            "model=\"ariel_gecko\"",
            "model=\"spatial_ee_arena\"",
            1,
        );
        let body_opening = format!("<body name=\"{CORE_BODY}\" pos=\"0 0 {SPAWN_HEIGHT}\">");
        if body.matches(&body_opening).count() != 1 {
            return Err(ArenaError::Template(format!(
                "the robot must start with `{body_opening}` exactly once"
            )));
        }
        for name in JOINT_NAMES {
            let joint = format!("<joint name=\"{name}\"");
            let actuator = format!("<position name=\"{name}\" joint=\"{name}\"");
            if !body.contains(&joint) || !actuators.contains(&actuator) {
                return Err(ArenaError::Template(format!(
                    "joint `{name}` or its position actuator is missing"
                )));
            }
        }
        Ok(Self {
            body: body.to_string(),
            actuators: actuators.to_string(),
            header,
        })
    }

    /// The shipped gecko.
    pub fn ariel() -> Self {
        Self::parse(GECKO_MJCF).expect("assets/gecko.xml is the template the crate is tested with")
    }

    /// `<mujoco ...>` up to (not including) `<worldbody>`: compiler, option
    /// and visual settings shared by every world.
    pub(crate) fn header(&self) -> &str {
        &self.header
    }

    /// Append one robot body, named with `prefix`, its frame at `at` =
    /// (x, y, lift) with `yaw` (the body origin `lift` m above its resting
    /// spawn height).
    pub(crate) fn write_body(&self, out: &mut String, prefix: &str, at: [f64; 3], yaw: f64) {
        let [x, y, lift] = at;
        if lift == 0.0 {
            out.push_str(&format!(
                "    <frame pos=\"{x:.17} {y:.17} 0\" euler=\"0 0 {yaw:.17}\">"
            ));
        } else {
            out.push_str(&format!(
                "    <frame pos=\"{x:.17} {y:.17} {lift:.17}\" euler=\"0 0 {yaw:.17}\">"
            ));
        }
        out.push_str(&prefix_names(&self.body, prefix));
        out.push_str("    </frame>\n");
    }

    /// Append the robot's actuators, named with `prefix`.
    pub(crate) fn write_actuators(&self, out: &mut String, prefix: &str) {
        out.push_str(&prefix_names(&self.actuators, prefix));
    }
}

/// Prefix every name and joint reference of an MJCF fragment.
fn prefix_names(fragment: &str, prefix: &str) -> String {
    fragment
        .replace("name=\"", &format!("name=\"{prefix}"))
        .replace("joint=\"", &format!("joint=\"{prefix}"))
}

/// The name prefix of robot `id` in a world.
pub(crate) fn robot_prefix(id: u32) -> String {
    format!("r{id}_")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn template_parses() {
        let t = GeckoTemplate::ariel();
        assert!(t.header().contains("implicitfast"));
        let mut s = String::new();
        t.write_body(&mut s, "r7_", [1.0, 2.0, 0.0], 0.5);
        assert!(s.contains("name=\"r7_core\""));
        assert!(s.contains("name=\"r7_root\""));
        assert!(!s.contains("name=\"core\""));
        let mut a = String::new();
        t.write_actuators(&mut a, "r7_");
        assert!(a.contains("joint=\"r7_neck\""));
    }

    #[test]
    fn template_without_markers_is_an_error() {
        let e = GeckoTemplate::parse("<mujoco/>").unwrap_err();
        assert!(e.to_string().contains("robot:begin"), "{e}");
    }
}
