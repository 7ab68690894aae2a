//! DDS context setup following the ROS 2 environment conventions.

use ros2_client::Context;
use ros2_client::dds::rustdds::DomainParticipantBuilder;

/// How a node joins DDS, from the ROS 2 environment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DdsSettings {
    /// `ROS_DOMAIN_ID` (default 0).
    pub domain_id: u16,
    /// Discovery and traffic on 127.0.0.1 only: `ROS_LOCALHOST_ONLY=1` or
    /// `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`.
    pub localhost_only: bool,
}

impl DdsSettings {
    /// Domain `domain_id` on 127.0.0.1 only: the DDS of the benches and
    /// tests, which never leaves the machine.
    pub fn localhost(domain_id: u16) -> Self {
        Self {
            domain_id,
            localhost_only: true,
        }
    }
}

/// A bad ROS environment variable.
#[derive(Debug, thiserror::Error)]
pub enum ContextError {
    /// `ROS_DOMAIN_ID` is not an integer in 0..=232.
    #[error("ROS_DOMAIN_ID = {0:?} is not allowed: must be an integer in [0, 232]")]
    DomainId(String),
    /// `ROS_AUTOMATIC_DISCOVERY_RANGE` has an unknown value.
    #[error(
        "ROS_AUTOMATIC_DISCOVERY_RANGE = {0:?} is not allowed: must be LOCALHOST, SUBNET, SYSTEM_DEFAULT or OFF"
    )]
    Range(String),
    /// DDS refused to start.
    #[error("starting DDS (domain {domain}): {message}")]
    Dds {
        /// Domain id.
        domain: u16,
        /// What RustDDS said.
        message: String,
    },
}

impl DdsSettings {
    /// Read `ROS_DOMAIN_ID`, `ROS_LOCALHOST_ONLY` and
    /// `ROS_AUTOMATIC_DISCOVERY_RANGE` through `var`.
    pub fn from_vars(var: impl Fn(&str) -> Option<String>) -> Result<Self, ContextError> {
        let domain_id = match var("ROS_DOMAIN_ID").filter(|v| !v.trim().is_empty()) {
            None => 0,
            Some(v) => v
                .trim()
                .parse::<u16>()
                .ok()
                .filter(|d| *d <= 232)
                .ok_or(ContextError::DomainId(v))?,
        };
        let mut localhost_only = var("ROS_LOCALHOST_ONLY").is_some_and(|v| v.trim() == "1");
        if let Some(range) = var("ROS_AUTOMATIC_DISCOVERY_RANGE").filter(|v| !v.trim().is_empty()) {
            match range.trim() {
                "LOCALHOST" => localhost_only = true,
                "SUBNET" | "SYSTEM_DEFAULT" | "OFF" => {}
                _ => return Err(ContextError::Range(range)),
            }
        }
        Ok(Self {
            domain_id,
            localhost_only,
        })
    }

    /// From the process environment.
    pub fn from_env() -> Result<Self, ContextError> {
        Self::from_vars(|k| std::env::var(k).ok())
    }
}

/// A ros2-client context for `settings`: localhost-only restricts RustDDS
/// to the loopback interface.
pub fn make_context(settings: DdsSettings) -> Result<Context, ContextError> {
    announce_type_hashes();
    let err = |e: &dyn std::fmt::Display| ContextError::Dds {
        domain: settings.domain_id,
        message: e.to_string(),
    };
    let mut builder = DomainParticipantBuilder::new(settings.domain_id);
    if settings.localhost_only {
        builder = builder.with_only_networks([std::net::Ipv4Addr::LOCALHOST]);
    }
    let participant = builder.build().map_err(|e| err(&e))?;
    Context::from_domain_participant(participant).map_err(|e| err(&e))
}

/// Every reader and writer of a type `msgs` defines announces its ROS 2
/// type hash in discovery, as Jazzy's rmw does (USER_DATA
/// `typehash=RIHS01_<hex>;`, REP 2016): `ros2 topic info -v` shows it, and
/// Jazzy peers can check it. Once per process.
fn announce_type_hashes() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        for ros_type in msgs::definitions::known_types() {
            if let (Some(hash), Some(dds)) = (msgs::type_hash(ros_type), dds_type_name(ros_type)) {
                ros2_client::dds::rustdds::discovery::set_type_user_data(
                    &dds,
                    format!("typehash={hash};").into_bytes(),
                );
            }
        }
    });
}

/// The DDS name of a ROS type: `pkg/msg/Name` is `pkg::msg::dds_::Name_`.
fn dds_type_name(ros_type: &str) -> Option<String> {
    let mut parts = ros_type.split('/');
    match (parts.next(), parts.next(), parts.next(), parts.next()) {
        (Some(pkg), Some(kind), Some(name), None) => Some(format!("{pkg}::{kind}::dds_::{name}_")),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dds_type_names_follow_the_ros_convention() {
        assert_eq!(
            dds_type_name("spatial_ee_msgs/msg/Roster").as_deref(),
            Some("spatial_ee_msgs::msg::dds_::Roster_")
        );
        assert_eq!(dds_type_name("Roster"), None);
    }

    fn settings(vars: &[(&str, &str)]) -> Result<DdsSettings, ContextError> {
        DdsSettings::from_vars(|k| {
            vars.iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        })
    }

    #[test]
    fn environment_conventions() {
        assert_eq!(
            settings(&[]).expect("ok"),
            DdsSettings {
                domain_id: 0,
                localhost_only: false
            }
        );
        let s = settings(&[("ROS_DOMAIN_ID", "42"), ("ROS_LOCALHOST_ONLY", "1")]).expect("ok");
        assert_eq!(
            s,
            DdsSettings {
                domain_id: 42,
                localhost_only: true
            }
        );
        assert!(
            settings(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")])
                .expect("ok")
                .localhost_only
        );
        assert!(
            !settings(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")])
                .expect("ok")
                .localhost_only
        );
        assert!(
            settings(&[("ROS_DOMAIN_ID", "300")])
                .unwrap_err()
                .to_string()
                .contains("[0, 232]")
        );
        assert!(settings(&[("ROS_DOMAIN_ID", "x")]).is_err());
        assert!(
            settings(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "MARS")])
                .unwrap_err()
                .to_string()
                .contains("LOCALHOST")
        );
    }
}
