//! ROS 2 command-line arguments, as rcl reads them, for the node binaries:
//! everything between `--ros-args` and `--` (or the end; the section may
//! repeat). What a node of this project can honour:
//!
//! - `-r __node:=NAME` / `-r __ns:=/NS` (`--remap`): the node's name and
//!   namespace, for the nodes whose peers do not know them by name;
//! - `-r FROM:=TO`: a topic remap, applied to every topic the node
//!   subscribes or publishes through [`crate::node`] (`NODE:FROM:=TO` only
//!   for the node named NODE);
//! - `-p NAME:=VALUE` (`--param`) and `--params-file FILE` (ROS parameter
//!   YAML: `NODE: {ros__parameters: {...}}`, `/**` for every node): each
//!   parameter is one the node reports (`ros2 param list`), set the way
//!   its own option or config key sets it;
//! - `--log-level LEVEL` (`debug`, `info`, `warn`, `error`, `fatal`) or
//!   `--log-level NAME:=LEVEL` for this node's name;
//! - `-e NAME` (`--enclave`): the security enclave the node loads under
//!   `ROS_SECURITY_ENABLE=true` (`crate::security`).
//!
//! Anything else (`--log-config-file`, the `--enable-*` and
//! `--disable-*` log switches, an unknown parameter or name) is refused
//! with its name, before the node starts.

use std::ffi::OsString;
use std::path::Path;
use std::sync::OnceLock;

/// How a parameter is set on the binary's own command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Param {
    /// `--flag VALUE`.
    Flag(&'static str),
    /// `--flag` when the value is `true`, nothing when `false`.
    Switch(&'static str),
    /// `--set KEY=VALUE`, a config key.
    Set(&'static str),
    /// Reported but not set on its own: what it follows from.
    Derived(&'static str),
}

/// What a node binary takes: its default node name, whether peers allow
/// it another, and its parameters.
#[derive(Debug)]
pub struct NodeSpec {
    /// The node's name without `--ros-args` (e.g. `physics`).
    pub name: &'static str,
    /// Why `__node` and `__ns` are refused (peers know the node by its
    /// name), or `None` when they are honoured.
    pub fixed_name: Option<&'static str>,
    /// Every parameter the node reports, and how it is set.
    pub params: &'static [(&'static str, Param)],
}

/// The ROS arguments the node honours, once read.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct RosArgs {
    /// `__node`.
    pub node: Option<String>,
    /// `__ns`.
    pub namespace: Option<String>,
    /// Topic remaps in order, absolute names.
    pub remaps: Vec<(String, String)>,
    /// The log level, as a tracing filter directive.
    pub log_level: Option<String>,
    /// `--enclave`.
    pub enclave: Option<String>,
}

static ARGS: OnceLock<RosArgs> = OnceLock::new();

/// This process's ROS arguments (none until [`take`] ran).
pub fn current() -> RosArgs {
    ARGS.get().cloned().unwrap_or_default()
}

/// The node's namespace and name: the `__ns` and `__node` given, or `/`
/// and `default`.
pub fn node_name(default: &str) -> (String, String) {
    let a = current();
    (
        a.namespace.unwrap_or_else(|| "/".to_owned()),
        a.node.unwrap_or_else(|| default.to_owned()),
    )
}

/// `topic` after the remaps given (the first that matches).
pub fn topic(topic: &str) -> String {
    ARGS.get()
        .and_then(|a| a.remaps.iter().find(|(from, _)| from == topic))
        .map_or_else(|| topic.to_owned(), |(_, to)| to.clone())
}

/// Reads the ROS arguments out of `argv` (the program name first) for the
/// node `spec`, keeps them for [`node_name`], [`topic`] and the log level,
/// and gives back the arguments for the binary's own parser: the rest, with
/// every parameter turned into its option. An error names the argument.
pub fn take(
    spec: &NodeSpec,
    argv: impl IntoIterator<Item = OsString>,
) -> Result<Vec<OsString>, String> {
    let (rest, args, params) = parse(spec, argv)?;
    let mut out = rest;
    for (name, value) in params {
        out.extend(option(spec, &name, &value)?);
    }
    let _ = ARGS.set(args);
    Ok(out)
}

/// [`take`] of the process's own arguments, for a binary's `main`: an
/// error is said as `program: ...` and ends the process with status 2, as
/// a bad option does.
pub fn take_or_exit(spec: &NodeSpec, program: &str) -> Vec<OsString> {
    take(spec, std::env::args_os()).unwrap_or_else(|e| {
        eprintln!("{program}: {e}");
        std::process::exit(2)
    })
}

/// The tracing directive of a ROS log level.
fn level(text: &str) -> Result<String, String> {
    match text.to_ascii_lowercase().as_str() {
        "debug" => Ok("debug".into()),
        "info" => Ok("info".into()),
        "warn" => Ok("warn".into()),
        "error" | "fatal" => Ok("error".into()),
        _ => Err(format!(
            "--log-level {text}: the levels are debug, info, warn, error and fatal"
        )),
    }
}

/// An absolute topic name: `chatter` is `/chatter` (the node's namespace
/// is `/` for every topic of this project).
fn absolute(name: &str) -> String {
    if name.starts_with('/') {
        name.to_owned()
    } else {
        format!("/{name}")
    }
}

type Parsed = (Vec<OsString>, RosArgs, Vec<(String, String)>);

fn parse(spec: &NodeSpec, argv: impl IntoIterator<Item = OsString>) -> Result<Parsed, String> {
    let mut rest = Vec::new();
    let mut args = RosArgs::default();
    let mut params: Vec<(String, String)> = Vec::new();
    let mut it = argv.into_iter();
    let mut in_ros = false;
    while let Some(a) = it.next() {
        if !in_ros {
            if a == "--ros-args" {
                in_ros = true;
            } else {
                rest.push(a);
            }
            continue;
        }
        let a = a
            .into_string()
            .map_err(|a| format!("ROS argument {a:?} is not UTF-8"))?;
        let mut value = |what: &str| {
            it.next()
                .and_then(|v| v.into_string().ok())
                .ok_or_else(|| format!("{what} needs a value"))
        };
        match a.as_str() {
            "--" => in_ros = false,
            "--ros-args" => {}
            "-r" | "--remap" => {
                let rule = value(&a)?;
                let (node, from, to) = split_rule(&a, &rule, "a remap is FROM:=TO")?;
                if node.is_some_and(|n| n != own(&args, spec).1) {
                    continue;
                }
                match from {
                    "__node" | "__name" => {
                        refuse_rename(spec, &a, &rule)?;
                        args.node = Some(to.to_owned());
                    }
                    "__ns" => {
                        refuse_rename(spec, &a, &rule)?;
                        args.namespace = Some(absolute(to));
                    }
                    f if f.starts_with("__") => {
                        return Err(format!("{a} {rule}: {f} is not supported by this node"));
                    }
                    f => args.remaps.push((absolute(f), absolute(to))),
                }
            }
            "-p" | "--param" => {
                let rule = value(&a)?;
                let (node, name, v) = split_rule(&a, &rule, "a parameter is NAME:=VALUE")?;
                if node.is_none_or(|n| n == own(&args, spec).1) {
                    params.push((name.to_owned(), v.to_owned()));
                }
            }
            "--params-file" => {
                let file = value(&a)?;
                params.extend(params_file(Path::new(&file), &own(&args, spec))?);
            }
            "--log-level" => {
                let v = value(&a)?;
                match v.split_once(":=") {
                    Some((name, l)) if name == own(&args, spec).1 => {
                        args.log_level = Some(level(l)?)
                    }
                    Some(_) => {}
                    None => args.log_level = Some(level(&v)?),
                }
            }
            "-e" | "--enclave" => args.enclave = Some(value(&a)?),
            other => {
                return Err(format!(
                    "ROS argument {other} is not supported by this node (it takes -r/--remap, \
                     -p/--param, --params-file, --log-level and -e/--enclave)"
                ));
            }
        }
    }
    Ok((rest, args, params))
}

/// A `[NODE:]LHS:=RHS` rule of `flag` as (NODE, LHS, RHS); `form` says
/// what it should look like when it has no `:=`. A rule with a NODE
/// applies to the node of that name only.
fn split_rule<'a>(
    flag: &str,
    rule: &'a str,
    form: &str,
) -> Result<(Option<&'a str>, &'a str, &'a str), String> {
    let (lhs, rhs) = rule
        .split_once(":=")
        .ok_or_else(|| format!("{flag} {rule}: {form}"))?;
    Ok(match lhs.rsplit_once(':') {
        Some((node, lhs)) => (Some(node), lhs, rhs),
        None => (None, lhs, rhs),
    })
}

/// The node's namespace and name under `args` (what `NODE:` prefixes and
/// parameter files match).
fn own(args: &RosArgs, spec: &NodeSpec) -> (String, String) {
    (
        args.namespace.clone().unwrap_or_else(|| "/".to_owned()),
        args.node.clone().unwrap_or_else(|| spec.name.to_owned()),
    )
}

fn refuse_rename(spec: &NodeSpec, flag: &str, rule: &str) -> Result<(), String> {
    match spec.fixed_name {
        Some(why) => Err(format!(
            "{flag} {rule}: the node {} cannot be renamed: {why}",
            spec.name
        )),
        None => Ok(()),
    }
}

/// The parameters of a ROS parameter file for the node `(ns, name)`: its
/// own section (`name`, `/name`, `ns/name`) and `/**`, values as YAML text.
fn params_file(
    file: &Path,
    (ns, name): &(String, String),
) -> Result<Vec<(String, String)>, String> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| format!("--params-file {}: {e}", file.display()))?;
    let doc: serde_yaml::Value = serde_yaml::from_str(&text)
        .map_err(|e| format!("--params-file {}: {e}", file.display()))?;
    let full = if ns == "/" {
        format!("/{name}")
    } else {
        format!("{ns}/{name}")
    };
    let mut out = Vec::new();
    let Some(map) = doc.as_mapping() else {
        return Err(format!(
            "--params-file {}: not a mapping of node names to ros__parameters",
            file.display()
        ));
    };
    for (key, section) in map {
        let key = key.as_str().unwrap_or_default();
        if !(key == "/**"
            || key == name
            || key == full
            || key.trim_start_matches('/') == full.trim_start_matches('/'))
        {
            continue;
        }
        let Some(p) = section.get("ros__parameters").and_then(|p| p.as_mapping()) else {
            return Err(format!(
                "--params-file {}: section {key} has no ros__parameters mapping",
                file.display()
            ));
        };
        for (k, v) in p {
            let k = k.as_str().ok_or_else(|| {
                format!(
                    "--params-file {}: a parameter name is not a string",
                    file.display()
                )
            })?;
            let v = serde_yaml::to_string(v)
                .map_err(|e| format!("--params-file {}: {k}: {e}", file.display()))?;
            out.push((k.to_owned(), v.trim_end().to_owned()));
        }
    }
    Ok(out)
}

/// The binary's own arguments that set parameter `name` to the YAML
/// `value`.
fn option(spec: &NodeSpec, name: &str, value: &str) -> Result<Vec<OsString>, String> {
    let Some((_, how)) = spec.params.iter().find(|(n, _)| *n == name) else {
        let known: Vec<&str> = spec.params.iter().map(|(n, _)| *n).collect();
        return Err(format!(
            "-p {name}:={value}: the node {} has no parameter {name} (it has {})",
            spec.name,
            known.join(", ")
        ));
    };
    let parsed: serde_yaml::Value = serde_yaml::from_str(value)
        .map_err(|e| format!("-p {name}:={value}: not a YAML value: {e}"))?;
    let plain = match &parsed {
        serde_yaml::Value::String(s) => s.clone(),
        serde_yaml::Value::Null => String::new(),
        _ => value.trim().to_owned(),
    };
    Ok(match how {
        Param::Flag(flag) => vec![(*flag).into(), plain.into()],
        Param::Switch(flag) => match parsed {
            serde_yaml::Value::Bool(true) => vec![(*flag).into()],
            serde_yaml::Value::Bool(false) => vec![],
            _ => return Err(format!("-p {name}:={value}: {name} is true or false")),
        },
        Param::Set(key) => vec!["--set".into(), format!("{key}={plain}").into()],
        Param::Derived(from) => {
            return Err(format!(
                "-p {name}:={value}: {name} is not set on its own: {from}"
            ));
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: NodeSpec = NodeSpec {
        name: "physics",
        fixed_name: None,
        params: &[
            ("seed", Param::Flag("--seed")),
            ("realtime", Param::Switch("--realtime")),
            ("decimation", Param::Set("window.decimation")),
            ("external_slots", Param::Set("slots.external")),
        ],
    };

    fn argv(a: &[&str]) -> Vec<OsString> {
        a.iter().map(OsString::from).collect()
    }

    fn strings(v: Vec<OsString>) -> Vec<String> {
        v.into_iter()
            .map(|s| s.into_string().expect("utf-8"))
            .collect()
    }

    #[test]
    fn names_remaps_parameters_and_the_level_are_read() {
        let (rest, args, params) = parse(
            &SPEC,
            argv(&[
                "physics_node",
                "--config",
                "c.yaml",
                "--ros-args",
                "-r",
                "__node:=arena",
                "-r",
                "__ns:=lab",
                "-r",
                "chatter:=/talk",
                "-r",
                "other:/x:=/y",
                "-p",
                "seed:=3",
                "--param",
                "arena:decimation:=5",
                "-p",
                "other:seed:=9",
                "--log-level",
                "WARN",
                "--",
                "--check",
            ]),
        )
        .expect("parses");
        assert_eq!(
            strings(rest),
            ["physics_node", "--config", "c.yaml", "--check"]
        );
        assert_eq!(args.node.as_deref(), Some("arena"));
        assert_eq!(args.namespace.as_deref(), Some("/lab"));
        assert_eq!(
            args.remaps,
            vec![("/chatter".to_owned(), "/talk".to_owned())]
        );
        assert_eq!(args.log_level.as_deref(), Some("warn"));
        assert_eq!(
            params,
            vec![
                ("seed".to_owned(), "3".to_owned()),
                ("decimation".to_owned(), "5".to_owned())
            ]
        );
    }

    #[test]
    fn parameters_become_the_binary_s_own_options() {
        let o = |n: &str, v: &str| option(&SPEC, n, v).map(strings);
        assert_eq!(o("seed", "3"), Ok(vec!["--seed".into(), "3".into()]));
        assert_eq!(o("seed", "'3'"), Ok(vec!["--seed".into(), "3".into()]));
        assert_eq!(o("realtime", "true"), Ok(vec!["--realtime".into()]));
        assert_eq!(o("realtime", "false"), Ok(vec![]));
        assert!(o("realtime", "3").is_err());
        assert_eq!(
            o("external_slots", "[1, 2]"),
            Ok(vec!["--set".into(), "slots.external=[1, 2]".into()])
        );
        let e = o("nosuch", "1").unwrap_err();
        assert!(
            e.contains("no parameter nosuch") && e.contains("seed, realtime"),
            "{e}"
        );
    }

    #[test]
    fn what_the_node_cannot_honour_is_refused_by_name() {
        for (a, named) in [
            (&["--ros-args", "--enclave"][..], "--enclave"),
            (
                &["--ros-args", "--log-config-file", "f"][..],
                "--log-config-file",
            ),
            (
                &["--ros-args", "--disable-rosout-logs"][..],
                "--disable-rosout-logs",
            ),
            (&["--ros-args", "-r", "__nope:=x"][..], "__nope"),
            (&["--ros-args", "--log-level", "loud"][..], "loud"),
            (&["--ros-args", "-p"][..], "-p"),
        ] {
            let e = parse(&SPEC, argv(a)).unwrap_err();
            assert!(e.contains(named), "{a:?}: {e}");
        }
        let fixed = NodeSpec {
            name: "controller_process",
            fixed_name: Some("the manager knows it by name"),
            params: &[],
        };
        let e = parse(&fixed, argv(&["--ros-args", "-r", "__node:=c"])).unwrap_err();
        assert!(e.contains("cannot be renamed"), "{e}");
        let (_, args, _) = parse(&fixed, argv(&["--ros-args", "-e", "/spatial_ee/x"])).unwrap();
        assert_eq!(args.enclave.as_deref(), Some("/spatial_ee/x"));
    }

    #[test]
    fn a_parameter_file_gives_the_node_s_section_and_every_node_s() {
        let dir = std::env::temp_dir().join(format!("ros-args-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let f = dir.join("p.yaml");
        std::fs::write(
            &f,
            "/**:\n  ros__parameters:\n    seed: 4\nphysics:\n  ros__parameters:\n    decimation: 5\n\
             other:\n  ros__parameters:\n    seed: 9\n",
        )
        .expect("file");
        let (_, _, params) = parse(
            &SPEC,
            argv(&[
                "x",
                "--ros-args",
                "--params-file",
                f.to_str().expect("utf-8"),
            ]),
        )
        .expect("parses");
        assert_eq!(
            params,
            vec![
                ("seed".to_owned(), "4".to_owned()),
                ("decimation".to_owned(), "5".to_owned())
            ]
        );
        std::fs::write(&f, "physics: 3\n").expect("file");
        assert!(
            parse(
                &SPEC,
                argv(&[
                    "x",
                    "--ros-args",
                    "--params-file",
                    f.to_str().expect("utf-8")
                ])
            )
            .is_err()
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
