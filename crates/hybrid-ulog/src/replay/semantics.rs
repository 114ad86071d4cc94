//! Which semantics a log's firmware followed: [`Semantics`], and [`detect`], from the log's
//! version or, without one, its parameters.

use crate::{Px4Version, Ulog};

/// Which semantics of `mc_att_control` a log's firmware followed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Semantics {
    /// PX4 v1.13 on (v1.15 cited; the timing of v1.13-v1.14 not checked): the quaternion
    /// law with `MC_YAW_WEIGHT`, hybrid-core's baseline; the setpoint used as soon as it is
    /// published.
    Quaternion,
    /// PX4 v1.11 and v1.12 (v1.11.2 cited): the same law; the setpoint copied at the start
    /// of each tick, one tick late when the controller generates it (Stabilized).
    QuaternionV1_11,
    /// PX4 up to v1.7 (v1.6.2 and late-2016 master cited): the rotation-matrix law
    /// ([`crate::legacy`]); no hybrid-core law reproduces it.
    LegacyDcm,
}

impl Semantics {
    /// Every semantics, for option parsing.
    pub const ALL: [Semantics; 3] = [Self::Quaternion, Self::QuaternionV1_11, Self::LegacyDcm];

    /// The name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Quaternion => "quaternion",
            Self::QuaternionV1_11 => "quaternion-v1.11",
            Self::LegacyDcm => "legacy-dcm",
        }
    }

    /// The semantics called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }

    /// What it means, in a line.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Quaternion => "quaternion law (PX4 v1.13+), setpoint used when published",
            Self::QuaternionV1_11 => {
                "quaternion law (PX4 v1.11-v1.12), setpoint used one tick late in Stabilized"
            }
            Self::LegacyDcm => "rotation-matrix law (PX4 <= v1.7), not hybrid-core's baseline",
        }
    }

    pub(super) fn is_legacy(self) -> bool {
        self == Self::LegacyDcm
    }
}

impl serde::Serialize for Semantics {
    /// As its [`Semantics::name`].
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// The semantics [`detect`] chose and why.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Detection {
    /// The semantics (the nearest one when `unsupported`).
    pub semantics: Semantics,
    /// Why, in a sentence.
    pub reason: String,
    /// Set when the log's firmware ran a law none of the semantics reproduces: what differs.
    pub unsupported: Option<String>,
}

/// The semantics of a log's firmware: from `ver_sw_release` when the log has one (up to
/// v1.7 legacy; v1.8-v1.10 unsupported: their quaternion law took its yaw weight from
/// `MC_YAW_P / mean(MC_ROLL_P, MC_PITCH_P)`, had no `MC_YAW_WEIGHT` and, in v1.8, a gained
/// feed-forward; v1.11-v1.12 [`Semantics::QuaternionV1_11`]; later
/// [`Semantics::Quaternion`]), otherwise from its parameters (`MC_YAW_WEIGHT` came with the
/// v1.11 law).
pub fn detect(log: &Ulog) -> Detection {
    let has_weight = log.parameters.contains_key("MC_YAW_WEIGHT");
    match log.px4_version() {
        Some(
            v @ Px4Version {
                major: 1, minor, ..
            },
        ) => {
            let semantics = match minor {
                0..=7 => Semantics::LegacyDcm,
                8..=12 => Semantics::QuaternionV1_11,
                _ => Semantics::Quaternion,
            };
            let unsupported = (8..=10).contains(&minor).then(|| {
                format!(
                    "PX4 {v} ran a quaternion law with the yaw weight MC_YAW_P / mean(MC_ROLL_P, \
                     MC_PITCH_P) instead of MC_YAW_WEIGHT, which no replay semantics reproduces"
                )
            });
            Detection {
                semantics,
                reason: format!("ver_sw_release is {v}"),
                unsupported,
            }
        }
        other => {
            let semantics = if has_weight {
                Semantics::Quaternion
            } else {
                Semantics::LegacyDcm
            };
            let what = other.map_or_else(
                || "no ver_sw_release".to_string(),
                |v| format!("ver_sw_release {v} is not a 1.x release"),
            );
            Detection {
                semantics,
                reason: format!(
                    "{what}; {} MC_YAW_WEIGHT",
                    if has_weight { "has" } else { "no" }
                ),
                unsupported: None,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::replay::{ReplayError, ReplayOptions, replay};
    use std::collections::BTreeMap;

    fn log(release: Option<u32>, parameters: &[&str]) -> Ulog {
        Ulog {
            file: "x.ulg".into(),
            complete: true,
            info: release
                .map(|r| ("ver_sw_release".to_string(), r.to_string()))
                .into_iter()
                .collect(),
            multi_info: BTreeMap::new(),
            parameters: parameters.iter().map(|p| (p.to_string(), 1.0)).collect(),
            parameter_changes: Vec::new(),
            topics: Vec::new(),
            available: BTreeMap::new(),
        }
    }

    #[test]
    fn the_semantics_follow_the_version_then_the_parameters() {
        let cases = [
            (
                Some(0x0106_0000),
                Semantics::LegacyDcm,
                "ver_sw_release is v1.6.0",
            ),
            (
                Some(0x0107_04FF),
                Semantics::LegacyDcm,
                "ver_sw_release is v1.7.4",
            ),
            (
                Some(0x010B_0200),
                Semantics::QuaternionV1_11,
                "ver_sw_release is v1.11.2",
            ),
            (
                Some(0x010C_03FF),
                Semantics::QuaternionV1_11,
                "ver_sw_release is v1.12.3",
            ),
            (
                Some(0x010D_00FF),
                Semantics::Quaternion,
                "ver_sw_release is v1.13.0",
            ),
            (
                Some(0x010F_0000),
                Semantics::Quaternion,
                "ver_sw_release is v1.15.0",
            ),
        ];
        for (release, semantics, reason) in cases {
            // The version wins over the parameters.
            let d = detect(&log(release, &["MC_YAW_WEIGHT"]));
            assert_eq!((d.semantics, d.reason.as_str()), (semantics, reason));
            assert!(d.unsupported.is_none());
        }
        // v1.8-v1.10: a law none of the semantics reproduces; refused unless one is asked for.
        for release in [0x0108_00FF, 0x0109_0200, 0x010A_01FF] {
            let d = detect(&log(Some(release), &[]));
            let why = d.unsupported.expect("unsupported");
            assert!(
                why.contains("MC_YAW_P / mean(MC_ROLL_P, MC_PITCH_P)"),
                "{why}"
            );
            let e = replay(&log(Some(release), &[]), &ReplayOptions::default()).unwrap_err();
            assert!(matches!(e, ReplayError::Unsupported { .. }), "{e}");
            assert!(
                e.to_string()
                    .ends_with("pass a semantics to replay it anyway"),
                "{e}"
            );
        }
        let d = detect(&log(None, &["MC_ROLL_TC"]));
        assert_eq!(d.semantics, Semantics::LegacyDcm);
        assert_eq!(d.reason, "no ver_sw_release; no MC_YAW_WEIGHT");
        let d = detect(&log(None, &["MC_YAW_WEIGHT"]));
        assert_eq!(d.semantics, Semantics::Quaternion);
        // A release that is not 1.x (a fork's numbering) falls back to the parameters.
        let d = detect(&log(Some(0x0200_0000), &[]));
        assert_eq!(d.semantics, Semantics::LegacyDcm);
        assert!(
            d.reason
                .starts_with("ver_sw_release v2.0.0 is not a 1.x release")
        );
        for s in Semantics::ALL {
            assert_eq!(Semantics::from_name(s.name()), Some(s));
        }
    }
}
