//! Read-only ROS 2 parameters: a node's parameters report how it was
//! started, read once; a set over the parameter services to another value
//! is refused with the reason (ros2-client checks the standard
//! `use_sim_time` itself).

use ros2_client::{NodeOptions, ParameterValue};

/// One read-only parameter: its name, value and what it is (what `ros2
/// param describe` shows).
pub type ReadOnly = (&'static str, ParameterValue, &'static str);

/// Node options (rosout on) that declare `params`, describe each as
/// read-only with its description, and refuse, through [`read_only`], any
/// set that would change one of them; `why` ends the refusal. `settable`
/// is what the node's `--ros-args -p` takes: the same names, or the node
/// would report a parameter that `-p` refuses (or take one it does not
/// report), which is a bug this panics on at start.
pub fn read_only_options(
    params: Vec<ReadOnly>,
    why: &'static str,
    settable: &crate::ros_args::NodeSpec,
) -> NodeOptions {
    if let Some(differ) = names_differ(&params, settable) {
        panic!("{differ}");
    }
    let fixed: Vec<(String, ParameterValue)> = params
        .iter()
        .map(|(n, v, _)| ((*n).to_owned(), v.clone()))
        .collect();
    params
        .into_iter()
        .fold(
            NodeOptions::new().enable_rosout(true),
            |o, (name, value, description)| {
                o.declare_parameter(name, value)
                    .describe_parameter(name, description, true)
            },
        )
        .parameter_validator(Box::new(move |name, value| {
            read_only(&fixed, name, value, why)
        }))
}

/// Why the parameters a node reports and the ones its `--ros-args` may set
/// differ, if they do.
fn names_differ(params: &[ReadOnly], settable: &crate::ros_args::NodeSpec) -> Option<String> {
    let reported: std::collections::BTreeSet<&str> = params.iter().map(|p| p.0).collect();
    let set: std::collections::BTreeSet<&str> = settable.params.iter().map(|p| p.0).collect();
    (reported != set).then(|| {
        format!(
            "node {}: parameters reported but not settable by --ros-args -p: {:?}; settable but \
             not reported: {:?}",
            settable.name,
            reported.difference(&set).collect::<Vec<_>>(),
            set.difference(&reported).collect::<Vec<_>>()
        )
    })
}

/// Accepts a set of `name` to `value` only when it changes nothing;
/// otherwise the refusal says the parameter is read-only and `why`.
pub fn read_only(
    fixed: &[(String, ParameterValue)],
    name: &str,
    value: &ParameterValue,
    why: &str,
) -> Result<(), String> {
    if fixed.iter().any(|(n, v)| n == name && v == value) {
        return Ok(());
    }
    Err(format!("parameter '{name}' is read-only: {why}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_set_that_changes_nothing_passes() {
        let fixed = vec![("seed".to_owned(), ParameterValue::Integer(3))];
        assert_eq!(
            read_only(&fixed, "seed", &ParameterValue::Integer(3), "fixed"),
            Ok(())
        );
        let refused = read_only(
            &fixed,
            "seed",
            &ParameterValue::Integer(4),
            "fixed at start",
        )
        .unwrap_err();
        assert_eq!(refused, "parameter 'seed' is read-only: fixed at start");
        assert!(read_only(&fixed, "other", &ParameterValue::Integer(3), "x").is_err());
    }

    #[test]
    fn reported_and_settable_names_must_agree() {
        use crate::ros_args::{NodeSpec, Param};
        let spec = NodeSpec {
            name: "n",
            fixed_name: None,
            params: &[
                ("seed", Param::Flag("--seed")),
                ("extra", Param::Flag("--extra")),
            ],
        };
        let seed: ReadOnly = ("seed", ParameterValue::Integer(3), "the seed");
        let other: ReadOnly = ("other", ParameterValue::Integer(1), "other");
        let extra: ReadOnly = ("extra", ParameterValue::Integer(1), "extra");
        assert_eq!(names_differ(&[seed.clone(), extra], &spec), None);
        let why = names_differ(&[seed, other], &spec).expect("they differ");
        assert!(
            why.contains(r#"not settable by --ros-args -p: ["other"]"#)
                && why.contains(r#"not reported: ["extra"]"#),
            "{why}"
        );
    }
}
