//! The render model: the window's own arena MJCF with what only the video
//! shows (robot colours, labels, zones on the floor, the offscreen buffer
//! size, no shadows). It is a separate model: the physics of the window is
//! never touched, its state is copied over frame by frame (the joint
//! layout is the same, since only visual elements change).

use crate::VideoError;

/// What the video shows of one robot.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotLook {
    /// Individual id (its bodies are named `r<id>_...` in the arena MJCF).
    pub id: u64,
    /// Colour of its core box, RGB in [0, 1].
    pub rgb: [f32; 3],
    /// Text drawn next to it.
    pub label: String,
}

/// What the render model adds to the arena.
#[derive(Debug, Clone)]
pub struct SceneLook {
    /// Every robot of the window, any order.
    pub robots: Vec<RobotLook>,
    /// Zone centres, m.
    pub zones: Vec<[f64; 2]>,
    /// Zone radius, m.
    pub zone_radius: f64,
    /// World box, m.
    pub width: f64,
    /// World box, m.
    pub height: f64,
    /// Offscreen buffer, px.
    pub size: (u32, u32),
    /// An orthographic view of this vertical extent, m; `None`: MuJoCo's
    /// default perspective (fovy 45 degrees).
    pub fovy: Option<f64>,
}

/// The colour of the zone discs (translucent orange).
pub const ZONE_RGBA: &str = "1.0 0.55 0.1 0.35";

fn missing(what: String) -> VideoError {
    VideoError::RenderModel(format!(
        "{what} not found in the arena MJCF (assets/gecko.xml changed?)"
    ))
}

/// The render MJCF made from `arena_xml` (what `arena::Arena::xml` holds
/// for the window's roster).
pub fn render_xml(arena_xml: &str, look: &SceneLook) -> Result<String, VideoError> {
    let mut xml = arena_xml.to_string();
    let (w, h) = look.size;
    let fovy = look.fovy.map_or(String::new(), |f| {
        format!(" fovy=\"{f}\" orthographic=\"true\"")
    });
    let global = "<global offwidth=\"640\" offheight=\"480\"/>";
    if !xml.contains(global) {
        return Err(missing(format!("`{global}`")));
    }
    // Labels readable on a 1280x720 frame; the haze off (it greys the far
    // side of the arena).
    xml = xml.replacen(
        global,
        &format!(
            "<global offwidth=\"{w}\" offheight=\"{h}\"{fovy}/>\n    <map haze=\"0\"/>\n    <rgba haze=\"0.12 0.13 0.15 1\"/>\n    <headlight ambient=\"0.25 0.25 0.25\" diffuse=\"0.35 0.35 0.35\"/>"
        ),
        1,
    );
    // A darker floor than the physics model's: colours and labels stand out.
    let floor = "rgba=\"0.8 0.8 0.8 1\"/>";
    if !xml.contains(floor) {
        return Err(missing("the floor's colour".into()));
    }
    xml = xml.replacen(floor, "rgba=\"0.42 0.44 0.47 1\"/>", 1);
    let light = "directional=\"true\"/>";
    if !xml.contains(light) {
        return Err(missing("the directional light".into()));
    }
    // No shadows: a robot's shadow would shift its blob in the top view.
    xml = xml.replacen(
        light,
        "directional=\"true\" castshadow=\"false\" diffuse=\"0.45 0.45 0.45\" specular=\"0.05 0.05 0.05\"/>",
        1,
    );
    for r in &look.robots {
        let core = format!("name=\"r{}_core\" type=\"box\"", r.id);
        let at = xml
            .find(&core)
            .ok_or_else(|| missing(format!("the core geom of robot {}", r.id)))?;
        let end = at + xml[at..].find("/>").ok_or_else(|| missing(core.clone()))?;
        let rgba_at = xml[at..end]
            .find("rgba=\"")
            .map(|i| at + i)
            .ok_or_else(|| missing(format!("the rgba of robot {}'s core", r.id)))?;
        let rgba_end = rgba_at
            + 6
            + xml[rgba_at + 6..]
                .find('"')
                .ok_or_else(|| missing(core.clone()))?;
        let [cr, cg, cb] = r.rgb;
        xml.replace_range(rgba_at..=rgba_end, &format!("rgba=\"{cr} {cg} {cb} 1\""));
        let root = format!("<freejoint name=\"r{}_root\"/>", r.id);
        let root_at = xml
            .find(&root)
            .ok_or_else(|| missing(format!("the free joint of robot {}", r.id)))?;
        // The label sits above the core box (site labels are drawn where
        // the site is); the site itself is a speck.
        let label = escape(&r.label);
        xml.insert_str(
            root_at + root.len(),
            &format!("<site name=\"{label}\" pos=\"0 0.1 0.2\" size=\"0.005\" rgba=\"1 1 1 1\"/>"),
        );
    }
    let mut zones = String::new();
    for (k, c) in look.zones.iter().enumerate() {
        // The periodic world: a disc across an edge is drawn on both sides.
        for dx in [-look.width, 0.0, look.width] {
            for dy in [-look.height, 0.0, look.height] {
                let (x, y) = (c[0] + dx, c[1] + dy);
                let r = look.zone_radius;
                if x + r < 0.0 || x - r > look.width || y + r < 0.0 || y - r > look.height {
                    continue;
                }
                zones.push_str(&format!(
                    "    <geom name=\"zone{k}_{}_{}\" type=\"cylinder\" size=\"{r} 0.0015\" pos=\"{x} {y} 0.0015\" rgba=\"{ZONE_RGBA}\" contype=\"0\" conaffinity=\"0\" group=\"1\"/>\n",
                    (dx / look.width.max(1e-9)).round() as i64 + 1,
                    (dy / look.height.max(1e-9)).round() as i64 + 1,
                ));
            }
        }
    }
    let end = "  </worldbody>";
    let at = xml
        .find(end)
        .ok_or_else(|| missing("`</worldbody>`".into()))?;
    xml.insert_str(at, &zones);
    Ok(xml)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A colour of hue `h` (turns, any real), fully saturated and bright: the
/// lineage colours.
pub fn hue(h: f64) -> [f32; 3] {
    record::hue_rgb(h).map(|c| c as f32)
}

/// The fitness colour of `u` in [0, 1]: blue (worst) through green to red
/// (best) of the window's robots.
pub fn ramp(u: f64) -> [f32; 3] {
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        0.0
    };
    hue((1.0 - u) * 2.0 / 3.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arena_xml(ids: &[u32]) -> String {
        let mut arena = arena::Arena::new(arena::ArenaConfig {
            width: 25.0,
            height: 25.0,
            max_robots: 10,
            ..Default::default()
        })
        .unwrap();
        let roster: Vec<arena::Spawn> = ids
            .iter()
            .enumerate()
            .map(|(i, &id)| arena::Spawn {
                id,
                pose: arena::Pose::new(2.0 + 3.0 * i as f64, 5.0, 0.3),
            })
            .collect();
        arena.rebuild(&roster).unwrap();
        arena.xml().to_string()
    }

    #[test]
    fn the_render_model_compiles_with_the_physics_joint_layout() {
        let xml = arena_xml(&[3, 17]);
        let look = SceneLook {
            robots: vec![
                RobotLook {
                    id: 3,
                    rgb: [1.0, 0.0, 0.0],
                    label: "#3 \"1.5\" m".into(),
                },
                RobotLook {
                    id: 17,
                    rgb: [0.0, 1.0, 0.0],
                    label: "#17".into(),
                },
            ],
            zones: vec![[0.5, 12.0], [12.0, 12.0]],
            zone_radius: 2.0,
            width: 25.0,
            height: 25.0,
            size: (320, 240),
            fovy: Some(26.0),
        };
        let render = render_xml(&xml, &look).unwrap();
        let physics = mujoco_rs::prelude::MjModel::from_xml_string(&xml).unwrap();
        let model = mujoco_rs::prelude::MjModel::from_xml_string(&render).unwrap();
        assert_eq!(model.ffi().nq, physics.ffi().nq);
        assert_eq!(model.ffi().nu, physics.ffi().nu);
        assert_eq!(model.ffi().nsite, 2);
        // Zone 0 crosses the left edge: drawn twice; zone 1 once.
        assert_eq!(model.ffi().ngeom, physics.ffi().ngeom + 3);
        assert_eq!(model.vis().global.offwidth, 320);
        let core = model.name_to_id(mujoco_rs::prelude::MjtObjBase::mjOBJ_GEOM, "r17_core");
        assert_eq!(
            model.geom_rgba()[core.unwrap() as usize],
            [0.0, 1.0, 0.0, 1.0]
        );
    }

    #[test]
    fn a_robot_missing_from_the_arena_is_named() {
        let xml = arena_xml(&[3]);
        let look = SceneLook {
            robots: vec![RobotLook {
                id: 4,
                rgb: [1.0; 3],
                label: String::new(),
            }],
            zones: vec![],
            zone_radius: 1.0,
            width: 25.0,
            height: 25.0,
            size: (64, 64),
            fovy: None,
        };
        let e = render_xml(&xml, &look).unwrap_err().to_string();
        assert!(e.contains("robot 4"), "{e}");
    }

    #[test]
    fn colours_stay_in_range() {
        for k in 0..50 {
            for c in hue(k as f64 * 0.618)
                .into_iter()
                .chain(ramp(k as f64 / 49.0))
            {
                assert!((0.0..=1.0).contains(&c));
            }
        }
        assert_eq!(ramp(0.0), [0.0, 0.0, 1.0]);
        assert_eq!(ramp(1.0), [1.0, 0.0, 0.0]);
    }
}
