//! The scenarios shipped in `scenarios/`, compiled in so `hybrid run NAME` and
//! `hybrid_attitude.run("NAME")` work from any directory. A test checks this list against
//! the directory.

use crate::{Scenario, ScenarioError};
use std::path::Path;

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

/// `(name, TOML text)` of every bundled campaign (`scenarios/campaigns/`), sorted by name.
pub const CAMPAIGNS: &[(&str, &str)] = &[
    (
        "adversarial_band",
        include_str!("../../../scenarios/campaigns/adversarial_band.toml"),
    ),
    (
        "delta_sweep",
        include_str!("../../../scenarios/campaigns/delta_sweep.toml"),
    ),
    (
        "noise_sweep",
        include_str!("../../../scenarios/campaigns/noise_sweep.toml"),
    ),
    (
        "uniform_so3",
        include_str!("../../../scenarios/campaigns/uniform_so3.toml"),
    ),
    (
        "yaw180_seeds",
        include_str!("../../../scenarios/campaigns/yaw180_seeds.toml"),
    ),
];

/// The bundled campaign called `name` (with or without `.toml`).
pub fn find_campaign(name: &str) -> Option<&'static str> {
    let name = name.strip_suffix(".toml").unwrap_or(name);
    CAMPAIGNS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
}

/// The bundled scenario called `name` (with or without `.toml`).
pub fn find(name: &str) -> Option<&'static str> {
    let name = name.strip_suffix(".toml").unwrap_or(name);
    SCENARIOS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
}

/// A scenario named the way users name one: a path to a TOML file, or a bundled name.
/// Returns it with its source (`the/path.toml` or `bundled:NAME`).
pub fn resolve(arg: &str) -> Result<(Scenario, String), ScenarioError> {
    let path = Path::new(arg);
    if path.is_file() {
        return Ok((Scenario::load(path)?, arg.to_string()));
    }
    if let Some(text) = find(arg) {
        let name = arg.strip_suffix(".toml").unwrap_or(arg);
        let file = format!("scenarios/{name}.toml (bundled)");
        return Ok((
            Scenario::from_toml_named(text, &file)?,
            format!("bundled:{name}"),
        ));
    }
    Err(ScenarioError::NotFound {
        name: arg.to_string(),
        reason: if path.exists() {
            "not a file".into()
        } else {
            "no such file, and no bundled scenario of that name (`hybrid list` shows them)".into()
        },
    })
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
            let s = crate::Scenario::from_toml(text).unwrap();
            assert_eq!(&s.file.name, name, "a scenario's `name` is its file name");
        }
    }

    #[test]
    fn the_campaign_list_is_the_campaigns_directory() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/campaigns");
        let mut on_disk: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| {
                let name = e.unwrap().file_name().into_string().unwrap();
                name.strip_suffix(".toml").map(str::to_string)
            })
            .collect();
        on_disk.sort();
        let listed: Vec<&str> = super::CAMPAIGNS.iter().map(|(n, _)| *n).collect();
        assert_eq!(on_disk, listed);
        for (name, text) in super::CAMPAIGNS {
            let c = crate::campaign::Campaign::from_toml_named(text, name, None).unwrap();
            assert_eq!(c.name(), *name, "a campaign's `name` is its file name");
        }
    }
}
