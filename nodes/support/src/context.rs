//! DDS context setup following the ROS 2 environment conventions.

use ros2_client::Context;
use ros2_client::dds::rustdds::{DomainParticipantBuilder, DomainParticipantSecurityConfigFiles};

use crate::security::{Secure, Security};

/// How a node joins DDS, from the ROS 2 environment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DdsSettings {
    /// `ROS_DOMAIN_ID` (default 0).
    pub domain_id: u16,
    /// Discovery and traffic on 127.0.0.1 only: `ROS_LOCALHOST_ONLY=1` or
    /// `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`.
    pub localhost_only: bool,
    /// Whether discovery also reaches the hosts of `ROS_STATIC_PEERS`
    /// (read from the environment when the context is made): true for
    /// the settings of the ROS 2 environment, false for the benches' and
    /// tests' [`DdsSettings::localhost`].
    pub static_peers: bool,
    /// Where the participant's DDS Security comes from
    /// ([`crate::security`]): the ROS 2 variables (`ROS_SECURITY_ENABLE`,
    /// ..., read when the context is made) for the settings of the ROS 2
    /// environment, none for [`DdsSettings::localhost`].
    pub security: Security,
}

impl DdsSettings {
    /// Domain `domain_id` on 127.0.0.1 only: the DDS of the benches and
    /// tests, which never leaves the machine.
    pub fn localhost(domain_id: u16) -> Self {
        Self {
            domain_id,
            localhost_only: true,
            static_peers: false,
            security: Security::Off,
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
    /// `ROS_STATIC_PEERS` names a host that cannot be used.
    #[error("ROS_STATIC_PEERS: {0}")]
    StaticPeers(String),
    /// Security is enforced and this node has no enclave to load.
    #[error(transparent)]
    Security(#[from] crate::security::Refused),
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
        // Checked now, so that a bad value is refused before anything starts.
        static_peers(
            var("ROS_STATIC_PEERS").as_deref().unwrap_or(""),
            localhost_only,
        )?;
        Ok(Self {
            domain_id,
            localhost_only,
            static_peers: true,
            security: Security::Environment,
        })
    }

    /// From the process environment.
    pub fn from_env() -> Result<Self, ContextError> {
        Self::from_vars(|k| std::env::var(k).ok())
    }
}

/// A ros2-client context for `settings`: localhost-only restricts RustDDS
/// to the loopback interface; under `ROS_SECURITY_ENABLE=true` the
/// participant loads this node's enclave (authentication, access control
/// and encryption by RustDDS's builtin plugins).
pub fn make_context(settings: DdsSettings) -> Result<Context, ContextError> {
    announce_type_hashes();
    let err = |e: &dyn std::fmt::Display| ContextError::Dds {
        domain: settings.domain_id,
        message: e.to_string(),
    };
    let peers = if settings.static_peers {
        static_peers(
            std::env::var("ROS_STATIC_PEERS")
                .ok()
                .as_deref()
                .unwrap_or(""),
            settings.localhost_only,
        )?
    } else {
        Vec::new()
    };
    ros2_client::dds::rustdds::discovery::set_static_peers(peers);
    let mut builder = DomainParticipantBuilder::new(settings.domain_id);
    if settings.localhost_only {
        builder = builder.with_only_networks([std::net::Ipv4Addr::LOCALHOST]);
    }
    let secure = match settings.security {
        Security::Off => Secure::Off,
        Security::Environment => crate::security::from_process()?,
        Security::Enforce { keystore, enclave } => crate::security::resolve(
            |k| match k {
                "ROS_SECURITY_ENABLE" => Some("true".into()),
                "ROS_SECURITY_STRATEGY" => Some("Enforce".into()),
                "ROS_SECURITY_KEYSTORE" => Some(keystore.display().to_string()),
                _ => None,
            },
            None,
            enclave,
        )?,
    };
    match secure {
        Secure::Off => {}
        Secure::Unsecured(why) => tracing::warn!(
            "ROS_SECURITY_ENABLE=true, but this node runs unsecured (the strategy is \
             Permissive; ROS_SECURITY_STRATEGY=Enforce refuses instead): {why}"
        ),
        Secure::Enclave { enclave, dir } => {
            tracing::info!("security: enclave {enclave} ({})", dir.display());
            builder = builder.builtin_security(
                DomainParticipantSecurityConfigFiles::with_ros_default_names(dir, String::new()),
            );
        }
    }
    let participant = builder.build().map_err(|e| err(&e))?;
    Context::from_domain_participant(participant).map_err(|e| err(&e))
}

/// The hosts of `ROS_STATIC_PEERS` (`host;host;...`, IPv4 addresses or
/// names), which discovery also reaches by unicast, as rmw does. With
/// localhost-only discovery only loopback peers can be reached: another
/// host is refused, naming the setting that reaches it.
pub fn static_peers(
    value: &str,
    localhost_only: bool,
) -> Result<Vec<std::net::IpAddr>, ContextError> {
    use std::net::ToSocketAddrs;
    let mut peers = Vec::new();
    for host in value.split(';').map(str::trim).filter(|h| !h.is_empty()) {
        let ip = host
            .parse::<std::net::Ipv4Addr>()
            .map(std::net::IpAddr::V4)
            .ok()
            .or_else(|| {
                (host, 0)
                    .to_socket_addrs()
                    .ok()?
                    .find(std::net::SocketAddr::is_ipv4)
                    .map(|a| a.ip())
            })
            .ok_or_else(|| {
                ContextError::StaticPeers(format!("{host:?} is no IPv4 address or known host name"))
            })?;
        if localhost_only && !ip.is_loopback() {
            return Err(ContextError::StaticPeers(format!(
                "{host} is another machine, which localhost-only discovery (ROS_LOCALHOST_ONLY=1 or \
                 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) cannot reach: set ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET"
            )));
        }
        if !peers.contains(&ip) {
            peers.push(ip);
        }
    }
    Ok(peers)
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
    fn static_peers_are_addresses_and_need_a_range_beyond_localhost() {
        let ip = |s: &str| s.parse::<std::net::IpAddr>().unwrap();
        assert!(static_peers("", false).unwrap().is_empty());
        assert_eq!(
            static_peers("10.77.0.1; 10.77.0.2;;10.77.0.1", false).unwrap(),
            vec![ip("10.77.0.1"), ip("10.77.0.2")]
        );
        assert_eq!(
            static_peers("127.0.0.1", true).unwrap(),
            vec![ip("127.0.0.1")]
        );
        let e = static_peers("10.77.0.1", true).unwrap_err().to_string();
        assert!(e.contains("ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET"), "{e}");
    }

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
                localhost_only: false,
                static_peers: true,
                security: Security::Environment
            }
        );
        let s = settings(&[("ROS_DOMAIN_ID", "42"), ("ROS_LOCALHOST_ONLY", "1")]).expect("ok");
        assert_eq!(
            s,
            DdsSettings {
                domain_id: 42,
                localhost_only: true,
                static_peers: true,
                security: Security::Environment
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
