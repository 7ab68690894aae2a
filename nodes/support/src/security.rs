//! DDS Security from the ROS 2 environment, as rcl reads it: with
//! `ROS_SECURITY_ENABLE=true` a node loads its enclave from the SROS2
//! keystore `ROS_SECURITY_KEYSTORE` (the folder `enclaves/<enclave>` with
//! the files rmw names: `identity_ca.cert.pem`, `cert.pem`, `key.pem`,
//! `permissions_ca.cert.pem`, `governance.p7s`, `permissions.p7s`). The
//! enclave is `ROS_SECURITY_ENCLAVE_OVERRIDE`, else `--ros-args --enclave`,
//! else the binary's own (`/spatial_ee/physics`, ...). Under
//! `ROS_SECURITY_STRATEGY=Enforce` a node without its enclave refuses to
//! start; otherwise (rcl's Permissive) it says so and runs unsecured.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The files of an enclave folder, by rmw's names.
pub const ENCLAVE_FILES: [&str; 6] = [
    "identity_ca.cert.pem",
    "cert.pem",
    "key.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.p7s",
];

static DEFAULT_ENCLAVE: OnceLock<String> = OnceLock::new();

/// The enclave this binary loads unless told another (`/spatial_ee/...`);
/// set once by its `main`, before its DDS context is made.
pub fn set_default_enclave(name: impl Into<String>) {
    let _ = DEFAULT_ENCLAVE.set(name.into());
}

/// Where a participant's security settings come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Security {
    /// None: plain DDS.
    Off,
    /// The ROS 2 variables of the process ([`from_process`]).
    Environment,
    /// The enclave `enclave` of `keystore`, enforced (for the benches,
    /// which start secured nodes and a secured manager side by side with
    /// plain ones).
    Enforce {
        /// The keystore folder.
        keystore: &'static Path,
        /// The enclave, e.g. `/spatial_ee/evolution_manager`.
        enclave: &'static str,
    },
}

/// What the security variables ask of a node's participant.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Secure {
    /// Security is off (`ROS_SECURITY_ENABLE` is not `true`).
    Off,
    /// Load the enclave folder `dir` (called `enclave` in messages).
    Enclave {
        /// The enclave's name, e.g. `/spatial_ee/physics`.
        enclave: String,
        /// `KEYSTORE/enclaves/<enclave>`.
        dir: PathBuf,
    },
    /// Permissive and no usable enclave: run unsecured, and say why.
    Unsecured(String),
}

/// Security requested and impossible under `Enforce`.
#[derive(Debug, thiserror::Error)]
#[error("ROS_SECURITY_STRATEGY=Enforce: {0}")]
pub struct Refused(pub String);

/// What to do, from the variables `var` gives, the `--enclave` argument
/// and the binary's default enclave.
pub fn resolve(
    var: impl Fn(&str) -> Option<String>,
    enclave_arg: Option<&str>,
    default_enclave: &str,
) -> Result<Secure, Refused> {
    let on = |k: &str| var(k).map(|v| v.trim().to_owned());
    if on("ROS_SECURITY_ENABLE").as_deref() != Some("true") {
        return Ok(Secure::Off);
    }
    let enforce = on("ROS_SECURITY_STRATEGY").as_deref() == Some("Enforce");
    let enclave = on("ROS_SECURITY_ENCLAVE_OVERRIDE")
        .filter(|v| !v.is_empty())
        .or_else(|| enclave_arg.map(str::to_owned))
        .unwrap_or_else(|| default_enclave.to_owned());
    let problem = match on("ROS_SECURITY_KEYSTORE").filter(|v| !v.is_empty()) {
        None => Err(
            "ROS_SECURITY_ENABLE=true and ROS_SECURITY_KEYSTORE is not set (make a \
             keystore with launch_scripts/keystore.sh KS and set ROS_SECURITY_KEYSTORE=KS)"
                .to_owned(),
        ),
        Some(ks) => enclave_dir(Path::new(&ks), &enclave),
    };
    match problem {
        Ok(dir) => Ok(Secure::Enclave { enclave, dir }),
        Err(why) if enforce => Err(Refused(why)),
        Err(why) => Ok(Secure::Unsecured(why)),
    }
}

/// The folder of `enclave` in keystore `ks`, when it holds every file.
fn enclave_dir(ks: &Path, enclave: &str) -> Result<PathBuf, String> {
    let rel = enclave.trim_start_matches('/');
    if !enclave.starts_with('/') || rel.split('/').any(|p| p.is_empty() || p == "..") {
        return Err(format!(
            "the enclave {enclave:?} is not an absolute name like /spatial_ee/physics"
        ));
    }
    let dir = ks.join("enclaves").join(rel);
    let missing: Vec<&str> = ENCLAVE_FILES
        .iter()
        .copied()
        .filter(|f| !dir.join(f).is_file())
        .collect();
    if missing.is_empty() {
        Ok(dir)
    } else {
        Err(format!(
            "no enclave {enclave} in the keystore {}: {} lacks {} (launch_scripts/keystore.sh \
             makes the enclaves of every node)",
            ks.display(),
            dir.display(),
            missing.join(", ")
        ))
    }
}

/// [`resolve`] for this process: its environment, its `--ros-args
/// --enclave` and its default enclave (`/` when its `main` set none).
pub fn from_process() -> Result<Secure, Refused> {
    let arg = crate::ros_args::current().enclave;
    resolve(
        |k| std::env::var(k).ok(),
        arg.as_deref(),
        DEFAULT_ENCLAVE.get().map_or("/", String::as_str),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A keystore folder removed on drop.
    struct Keystore(PathBuf);

    impl Keystore {
        fn path(&self) -> &Path {
            &self.0
        }
    }

    impl Drop for Keystore {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn keystore_with(enclave: &str, files: &[&str]) -> Keystore {
        static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let ks = Keystore(
            std::env::temp_dir().join(format!("security-test-{}-{n}", std::process::id())),
        );
        let dir = ks
            .path()
            .join("enclaves")
            .join(enclave.trim_start_matches('/'));
        std::fs::create_dir_all(&dir).expect("mkdir");
        for f in files {
            std::fs::write(dir.join(f), b"x").expect("write");
        }
        ks
    }

    fn vars<'a>(v: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| v.iter().find(|(n, _)| *n == k).map(|(_, x)| x.to_string())
    }

    #[test]
    fn off_unless_enabled() {
        assert_eq!(resolve(vars(&[]), None, "/a").unwrap(), Secure::Off);
        let v = [
            ("ROS_SECURITY_ENABLE", "1"),
            ("ROS_SECURITY_STRATEGY", "Enforce"),
        ];
        assert_eq!(resolve(vars(&v), None, "/a").unwrap(), Secure::Off);
    }

    #[test]
    fn the_enclave_comes_from_override_then_argument_then_default() {
        let ks = keystore_with("/spatial_ee/x", &ENCLAVE_FILES);
        let ks_s = ks.path().to_str().unwrap();
        let base = [
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_STRATEGY", "Enforce"),
            ("ROS_SECURITY_KEYSTORE", ks_s),
        ];
        let got = resolve(vars(&base), None, "/spatial_ee/x").unwrap();
        assert_eq!(
            got,
            Secure::Enclave {
                enclave: "/spatial_ee/x".into(),
                dir: ks.path().join("enclaves/spatial_ee/x")
            }
        );
        let e = resolve(vars(&base), Some("/spatial_ee/y"), "/spatial_ee/x")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no enclave /spatial_ee/y") && e.contains("cert.pem"),
            "{e}"
        );
        let mut over = base.to_vec();
        over.push(("ROS_SECURITY_ENCLAVE_OVERRIDE", "/spatial_ee/x"));
        assert!(matches!(
            resolve(vars(&over), Some("/spatial_ee/y"), "/z").unwrap(),
            Secure::Enclave { .. }
        ));
    }

    #[test]
    fn enforce_refuses_what_permissive_runs_unsecured() {
        let ks = keystore_with("/spatial_ee/x", &["cert.pem"]);
        let ks_s = ks.path().to_str().unwrap();
        let enforce = [
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_STRATEGY", "Enforce"),
            ("ROS_SECURITY_KEYSTORE", ks_s),
        ];
        let e = resolve(vars(&enforce), None, "/spatial_ee/x")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("Enforce") && e.contains("key.pem") && !e.contains(" cert.pem"),
            "{e}"
        );
        let permissive = [
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_KEYSTORE", ks_s),
        ];
        assert!(matches!(
            resolve(vars(&permissive), None, "/spatial_ee/x").unwrap(),
            Secure::Unsecured(_)
        ));
        let no_ks = [
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_STRATEGY", "Enforce"),
        ];
        let e = resolve(vars(&no_ks), None, "/a").unwrap_err().to_string();
        assert!(e.contains("ROS_SECURITY_KEYSTORE"), "{e}");
        let e = resolve(vars(&enforce), Some("spatial_ee/../x"), "/a")
            .unwrap_err()
            .to_string();
        assert!(e.contains("absolute"), "{e}");
    }
}
