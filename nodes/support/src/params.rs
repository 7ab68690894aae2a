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
/// set that would change one of them; `why` ends the refusal.
pub fn read_only_options(params: Vec<ReadOnly>, why: &'static str) -> NodeOptions {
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
}
