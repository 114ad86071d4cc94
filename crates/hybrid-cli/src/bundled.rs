//! The scenarios shipped in `scenarios/`, compiled into the binary so `hybrid run NAME`
//! works from any directory. A test checks this list against the directory.

/// `(name, TOML text)` of every bundled scenario, sorted by name.
pub const SCENARIOS: &[(&str, &str)] = &[
    (
        "adversarial_noise",
        include_str!("../../../scenarios/adversarial_noise.toml"),
    ),
    (
        "antx_circle",
        include_str!("../../../scenarios/antx_circle.toml"),
    ),
    (
        "antx_circle_noisy",
        include_str!("../../../scenarios/antx_circle_noisy.toml"),
    ),
    (
        "antx_position_step",
        include_str!("../../../scenarios/antx_position_step.toml"),
    ),
    (
        "antx_tracking",
        include_str!("../../../scenarios/antx_tracking.toml"),
    ),
    (
        "antx_yaw_step",
        include_str!("../../../scenarios/antx_yaw_step.toml"),
    ),
    (
        "mayhew_stabilization",
        include_str!("../../../scenarios/mayhew_stabilization.toml"),
    ),
    (
        "mayhew_unwinding",
        include_str!("../../../scenarios/mayhew_unwinding.toml"),
    ),
    (
        "su_tracking",
        include_str!("../../../scenarios/su_tracking.toml"),
    ),
    (
        "yaw180_noise",
        include_str!("../../../scenarios/yaw180_noise.toml"),
    ),
];

/// The bundled scenario called `name` (with or without `.toml`).
pub fn find(name: &str) -> Option<&'static str> {
    let name = name.strip_suffix(".toml").unwrap_or(name);
    SCENARIOS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    #[test]
    fn the_list_is_the_scenarios_directory() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
        let mut on_disk: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| {
                let name = e.unwrap().file_name().into_string().unwrap();
                name.strip_suffix(".toml").map(str::to_string)
            })
            .collect();
        on_disk.sort();
        let listed: Vec<&str> = super::SCENARIOS.iter().map(|(n, _)| *n).collect();
        assert_eq!(on_disk, listed);
        for (name, text) in super::SCENARIOS {
            let s = quad_sim::Scenario::from_toml(text).unwrap();
            assert_eq!(&s.file.name, name, "a scenario's `name` is its file name");
        }
    }
}
