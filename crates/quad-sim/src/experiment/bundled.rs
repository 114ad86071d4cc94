//! The scenarios shipped in `scenarios/`, compiled in so `hybrid run NAME` and
//! `hybrid_attitude.run("NAME")` work from any directory. A test checks this list against
//! the directory.

use crate::{Campaign, Scenario, ScenarioError};
use std::path::Path;

/// `(name, TOML text)` of every bundled scenario, sorted by name.
pub const SCENARIOS: &[(&str, &str)] = &[
    (
        "adversarial_noise",
        include_str!("../../../../scenarios/adversarial_noise.toml"),
    ),
    (
        "antx_circle",
        include_str!("../../../../scenarios/antx_circle.toml"),
    ),
    (
        "antx_circle_noisy",
        include_str!("../../../../scenarios/antx_circle_noisy.toml"),
    ),
    (
        "antx_hover_disturbed",
        include_str!("../../../../scenarios/antx_hover_disturbed.toml"),
    ),
    (
        "antx_position_step",
        include_str!("../../../../scenarios/antx_position_step.toml"),
    ),
    (
        "antx_tracking",
        include_str!("../../../../scenarios/antx_tracking.toml"),
    ),
    (
        "antx_yaw_step",
        include_str!("../../../../scenarios/antx_yaw_step.toml"),
    ),
    (
        "mayhew_stabilization",
        include_str!("../../../../scenarios/mayhew_stabilization.toml"),
    ),
    (
        "mayhew_unwinding",
        include_str!("../../../../scenarios/mayhew_unwinding.toml"),
    ),
    (
        "su_tracking",
        include_str!("../../../../scenarios/su_tracking.toml"),
    ),
    (
        "yaw180_noise",
        include_str!("../../../../scenarios/yaw180_noise.toml"),
    ),
];

/// `(name, TOML text)` of every bundled campaign (`scenarios/campaigns/`), sorted by name.
pub const CAMPAIGNS: &[(&str, &str)] = &[
    (
        "adversarial_band",
        include_str!("../../../../scenarios/campaigns/adversarial_band.toml"),
    ),
    (
        "delta_sweep",
        include_str!("../../../../scenarios/campaigns/delta_sweep.toml"),
    ),
    (
        "noise_sweep",
        include_str!("../../../../scenarios/campaigns/noise_sweep.toml"),
    ),
    (
        "robustness_margins",
        include_str!("../../../../scenarios/campaigns/robustness_margins.toml"),
    ),
    (
        "uniform_so3",
        include_str!("../../../../scenarios/campaigns/uniform_so3.toml"),
    ),
    (
        "wind_sweep",
        include_str!("../../../../scenarios/campaigns/wind_sweep.toml"),
    ),
    (
        "yaw180_seeds",
        include_str!("../../../../scenarios/campaigns/yaw180_seeds.toml"),
    ),
];

/// `(canonical name, text)` of the entry `name` (with or without `.toml`) of `list`.
fn lookup(
    list: &'static [(&'static str, &'static str)],
    name: &str,
) -> Option<(&'static str, &'static str)> {
    let name = name.strip_suffix(".toml").unwrap_or(name);
    list.iter().find(|(n, _)| *n == name).copied()
}

/// The bundled campaign called `name` (with or without `.toml`).
pub fn find_campaign(name: &str) -> Option<&'static str> {
    lookup(CAMPAIGNS, name).map(|(_, text)| text)
}

/// The bundled scenario called `name` (with or without `.toml`).
pub fn find(name: &str) -> Option<&'static str> {
    lookup(SCENARIOS, name).map(|(_, text)| text)
}

/// The bundled scenario `name`, validated (errors name it
/// `scenarios/NAME.toml (bundled)`), with its source `bundled:NAME`; `None` if there is
/// no such bundled scenario.
pub fn scenario(name: &str) -> Option<Result<(Scenario, String), ScenarioError>> {
    let (name, text) = lookup(SCENARIOS, name)?;
    let file = format!("scenarios/{name}.toml (bundled)");
    Some(Scenario::from_toml_named(text, &file).map(|s| (s, format!("bundled:{name}"))))
}

/// The bundled campaign `name`, validated (errors name it
/// `scenarios/campaigns/NAME.toml (bundled)`), with its source `bundled:NAME`; `None` if
/// there is no such bundled campaign.
pub fn campaign(name: &str) -> Option<Result<(Campaign, String), ScenarioError>> {
    let (name, text) = lookup(CAMPAIGNS, name)?;
    let file = format!("scenarios/campaigns/{name}.toml (bundled)");
    Some(Campaign::from_toml_named(text, &file, None).map(|c| (c, format!("bundled:{name}"))))
}

/// Something named the way users name one: a path to a file (`load`), else a bundled name
/// (`bundled`); `what` ("scenario", "campaign") words the error.
pub(crate) fn resolve_with<T>(
    arg: &str,
    what: &str,
    load: impl Fn(&Path) -> Result<T, ScenarioError>,
    bundled: impl Fn(&str) -> Option<Result<(T, String), ScenarioError>>,
) -> Result<(T, String), ScenarioError> {
    let path = Path::new(arg);
    if path.is_file() {
        return Ok((load(path)?, arg.to_string()));
    }
    if let Some(found) = bundled(arg) {
        return found;
    }
    Err(ScenarioError::NotFound {
        name: arg.to_string(),
        reason: if path.exists() {
            "not a file".into()
        } else {
            format!("no such file, and no bundled {what} of that name (`hybrid list` shows them)")
        },
    })
}

/// A scenario named the way users name one: a path to a TOML file, or a bundled name.
/// Returns it with its source (`the/path.toml` or `bundled:NAME`).
pub fn resolve(arg: &str) -> Result<(Scenario, String), ScenarioError> {
    resolve_with(arg, "scenario", |p| Scenario::load(p), scenario)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    /// The `.toml` files of `scenarios/DIR`, without the extension, sorted.
    fn toml_names_in(dir: &str) -> Vec<String> {
        let dir = format!("{}/../../scenarios/{dir}", env!("CARGO_MANIFEST_DIR"));
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| {
                let name = e.unwrap().file_name().into_string().unwrap();
                name.strip_suffix(".toml").map(str::to_string)
            })
            .collect();
        names.sort();
        names
    }

    #[test]
    fn the_list_is_the_scenarios_directory() {
        let listed: Vec<&str> = super::SCENARIOS.iter().map(|(n, _)| *n).collect();
        assert_eq!(toml_names_in(""), listed);
        for (name, text) in super::SCENARIOS {
            let s = crate::Scenario::from_toml(text).unwrap();
            assert_eq!(&s.file.name, name, "a scenario's `name` is its file name");
        }
    }

    #[test]
    fn the_campaign_list_is_the_campaigns_directory() {
        let listed: Vec<&str> = super::CAMPAIGNS.iter().map(|(n, _)| *n).collect();
        assert_eq!(toml_names_in("campaigns"), listed);
        for (name, text) in super::CAMPAIGNS {
            let c =
                crate::experiment::campaign::Campaign::from_toml_named(text, name, None).unwrap();
            assert_eq!(c.name(), *name, "a campaign's `name` is its file name");
        }
    }
}
