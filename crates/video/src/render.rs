//! Frames: the render model (see [`crate::scene`]) posed like the window's
//! arena and drawn by MuJoCo's renderer on an offscreen EGL context.

use std::sync::Arc;

use mujoco_rs::prelude::{MjData, MjModel, MjtCamera, MjtLabel, MjtObjBase, MjvCamera};
use mujoco_rs::renderer::MjRenderer;
use serde::Serialize;

use crate::scene::{RobotLook, SceneLook, hue, ramp, render_xml};
use crate::source::WindowSource;
use crate::{ColourBy, VideoError, VideoOptions};

/// Where the video looks from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Camera {
    /// Straight down on the whole periodic box, orthographic (distances on
    /// the floor are to scale: [`TopView`]).
    Top,
    /// Behind and above one robot (by id), following it.
    Follow(u64),
    /// Around the arena's centre, one turn per [`ORBIT_PERIOD_S`].
    Orbit,
}

/// Seconds of window time per turn of the orbit camera.
pub const ORBIT_PERIOD_S: f64 = 40.0;

/// The top camera's projection: world (x, y) in m to pixel (column, row)
/// from the top-left corner, `column = width/2 + (x - centre_x) *
/// px_per_m`, `row = height/2 - (y - centre_y) * px_per_m`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TopView {
    /// The world point at the frame's centre, m.
    pub centre: [f64; 2],
    /// Pixels per metre on the floor.
    pub px_per_m: f64,
}

/// Margin around the world box in the top view (fraction of its side).
const TOP_MARGIN: f64 = 0.04;

pub(crate) struct FrameRenderer {
    // Declared before the model: dropped first.
    renderer: MjRenderer,
    data: MjData<Arc<MjModel>>,
    camera: Camera,
    top: Option<TopView>,
}

impl FrameRenderer {
    /// The render model of `source`'s window and an offscreen renderer for
    /// it: fails here, before any simulation, when there is no GL.
    pub(crate) fn new(source: &WindowSource, o: &VideoOptions) -> Result<Self, VideoError> {
        let cfg = &source.config;
        let (w, h) = (cfg.world.width, cfg.world.height);
        let mut arena = arena::Arena::new(arena::ArenaConfig {
            width: w,
            height: h,
            max_robots: config::MAX_ROBOTS,
            ..Default::default()
        })
        .map_err(|e| VideoError::RenderModel(e.to_string()))?;
        let roster = source
            .start
            .robots
            .iter()
            .map(|r| {
                Ok(arena::Spawn {
                    id: u32::try_from(r.id)
                        .map_err(|_| VideoError::Input(format!("robot id {} too large", r.id)))?,
                    pose: arena::Pose::new(r.position[0], r.position[1], r.yaw),
                })
            })
            .collect::<Result<Vec<_>, VideoError>>()?;
        arena
            .rebuild(&roster)
            .map_err(|e| VideoError::Input(format!("the window's roster: {e}")))?;
        let aspect = f64::from(o.width) / f64::from(o.height);
        let extent = (1.0 + 2.0 * TOP_MARGIN) * h.max(w / aspect);
        let look = SceneLook {
            robots: looks(source, o.colour),
            zones: source.start.zones.clone(),
            zone_radius: cfg.zones.radius,
            width: w,
            height: h,
            size: (o.width, o.height),
            // An orthographic camera's fovy is its vertical extent, m.
            fovy: (o.camera == Camera::Top).then_some(extent),
        };
        let xml = render_xml(arena.xml(), &look)?;
        let model = MjModel::from_xml_string(&xml)
            .map_err(|e| VideoError::RenderModel(format!("{e:?}")))?;
        let model = Arc::new(model);
        let mut data = MjData::new(model.clone());
        data.forward();
        let mut cam = MjvCamera::default();
        let mut top = None;
        match o.camera {
            Camera::Top => {
                cam.type_ = MjtCamera::mjCAMERA_FREE as i32;
                cam.lookat = [w / 2.0, h / 2.0, 0.0];
                cam.distance = 2.0 * w.max(h);
                cam.azimuth = 90.0;
                cam.elevation = -90.0;
                cam.orthographic = 1;
                top = Some(TopView {
                    centre: [w / 2.0, h / 2.0],
                    px_per_m: f64::from(o.height) / extent,
                });
            }
            Camera::Follow(id) => {
                let body = model
                    .name_to_id(MjtObjBase::mjOBJ_BODY, &format!("r{id}_core"))
                    .ok_or_else(|| {
                        VideoError::Input(format!("robot {id} has no body in the window"))
                    })?;
                cam.type_ = MjtCamera::mjCAMERA_TRACKING as i32;
                cam.trackbodyid = body as i32;
                cam.distance = 2.5;
                cam.azimuth = 60.0;
                cam.elevation = -30.0;
            }
            Camera::Orbit => {
                cam.type_ = MjtCamera::mjCAMERA_FREE as i32;
                cam.lookat = [w / 2.0, h / 2.0, 0.0];
                cam.distance = 0.95 * w.max(h);
                cam.elevation = -40.0;
            }
        }
        let mut renderer = MjRenderer::builder()
            .width(o.width)
            .height(o.height)
            .camera(cam)
            .build(&model)
            .map_err(|e| {
                VideoError::Missing(format!(
                    "no offscreen OpenGL context ({e}): MuJoCo renders through EGL, on the CPU with Mesa's llvmpipe when there is no GPU; `bash launch_scripts/setup.sh` installs Debian's libegl1 and libgl1-mesa-dri"
                ))
            })?;
        renderer.opts_mut().label = MjtLabel::mjLABEL_SITE as i32;
        Ok(Self {
            renderer,
            data,
            camera: o.camera,
            top,
        })
    }

    pub(crate) fn top_view(&self) -> Option<TopView> {
        self.top
    }

    /// Draw the arena as `arena` holds it now, `t` s into the window.
    pub(crate) fn frame(&mut self, arena: &arena::Arena, t: f64) -> Result<&[u8], VideoError> {
        let qpos = arena.data().qpos();
        let dst = self.data.qpos_mut();
        if dst.len() != qpos.len() {
            return Err(VideoError::Render(format!(
                "the render model has {} positions, the arena {}",
                dst.len(),
                qpos.len()
            )));
        }
        dst.copy_from_slice(qpos);
        self.data.kinematics();
        if self.camera == Camera::Orbit {
            self.renderer.camera_mut().azimuth = 90.0 + 360.0 * t / ORBIT_PERIOD_S;
        }
        self.renderer
            .sync_data(&mut self.data)
            .map_err(|e| VideoError::Render(e.to_string()))?;
        self.renderer
            .render()
            .map_err(|e| VideoError::Render(e.to_string()))?;
        self.renderer
            .rgb_flat()
            .ok_or_else(|| VideoError::Render("RGB rendering is off".into()))
    }
}

/// Colour and label of every robot.
fn looks(source: &WindowSource, by: ColourBy) -> Vec<RobotLook> {
    let finite = || {
        source
            .robots
            .iter()
            .map(|r| r.fitness)
            .filter(|f| f.is_finite())
    };
    let lo = finite().fold(f64::INFINITY, f64::min);
    let hi = finite().fold(f64::NEG_INFINITY, f64::max);
    source
        .robots
        .iter()
        .map(|r| RobotLook {
            id: r.id,
            rgb: match by {
                // Golden-ratio hues: neighbouring founder ids far apart.
                ColourBy::Lineage => hue(r.founder as f64 * 0.618_033_988_749_895),
                ColourBy::Fitness => ramp(if hi > lo {
                    (r.fitness - lo) / (hi - lo)
                } else {
                    1.0
                }),
            },
            label: if r.fitness.is_finite() {
                format!("#{} {:.2}", r.id, r.fitness)
            } else {
                format!("#{} diverged", r.id)
            },
        })
        .collect()
}
