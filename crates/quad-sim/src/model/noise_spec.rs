//! The attitude-noise registry: every noise `[noise.attitude]` can name, declared once. A
//! noise is an [`AttitudeNoiseKind`], a variant of [`AttitudeNoiseSpec`] with its own file
//! keys (a key of another kind refused naming the kinds that have it), and one arm of
//! [`AttitudeNoiseSpec::noise`] (its validation into an [`AttitudeNoise`]).

use crate::fields::{
    EntryVariant, Problem, check_keys, non_negative, problem, read_keys, read_tag,
};
use crate::model::sensors::AttitudeNoise;
use serde::{Deserialize, Deserializer, Serialize};

/// Which attitude noise (the `kind` key of `[noise.attitude]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttitudeNoiseKind {
    /// None.
    None,
    /// Uniform, per quaternion component (the thesis').
    Uniform,
    /// Gaussian, per quaternion component.
    Gaussian,
    /// The adversarial flip near `eta_e = 0`.
    Adversarial,
}

impl AttitudeNoiseKind {
    /// Every kind.
    pub const ALL: [Self; 4] = [Self::None, Self::Uniform, Self::Gaussian, Self::Adversarial];

    /// The snake_case name used in files.
    pub fn name(&self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Uniform => "uniform",
            Self::Gaussian => "gaussian",
            Self::Adversarial => "adversarial",
        }
    }

    /// Its file keys, the tag (`kind`) first.
    pub fn keys(&self) -> &'static [&'static str] {
        match self {
            Self::None => &["kind", "delay_s"],
            Self::Uniform | Self::Gaussian => &["kind", "sigma", "delay_s"],
            Self::Adversarial => &["kind", "alpha", "lambda_s", "delay_s"],
        }
    }

    fn has(&self, key: &str) -> bool {
        self.keys().contains(&key)
    }

    /// Why `key`, a key of other kinds, is refused on this one.
    fn refusal(&self, key: &str) -> String {
        let holders: Vec<String> = Self::ALL
            .into_iter()
            .filter(|k| k.has(key))
            .map(|k| format!("\"{}\"", k.name()))
            .collect();
        let (names, verb) = match holders.split_last() {
            Some((last, [])) => (last.clone(), "takes"),
            Some((last, rest)) => (format!("{} or {last}", rest.join(", ")), "take"),
            None => (String::new(), "take"),
        };
        format!(
            "not a parameter of kind = \"{}\" (only {names} {verb} it)",
            self.name()
        )
    }
}

// ------------------------------------------------------------------ file keys, per kind

/// `kind = "none"`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoNoiseKeys {
    /// Measurement delay \[s\], default 0; a whole number of plant steps.
    pub delay_s: Option<f64>,
}

/// `kind = "uniform"` or `"gaussian"`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SigmaNoiseKeys {
    /// Standard deviation per quaternion component (required).
    pub sigma: Option<f64>,
    /// Measurement delay \[s\], default 0; a whole number of plant steps.
    pub delay_s: Option<f64>,
}

/// `kind = "adversarial"`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdversarialNoiseKeys {
    /// Band of `|eta_e|`, default 0.1, at most 1.
    pub alpha: Option<f64>,
    /// Look-ahead \[s\], default 0.1.
    pub lambda_s: Option<f64>,
    /// Measurement delay \[s\], default 0; a whole number of plant steps.
    pub delay_s: Option<f64>,
}

/// `[noise.attitude]`, tagged by `kind`; each kind has its own keys (written in the order
/// kind, sigma, alpha, lambda_s, delay_s, absent keys left out).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum AttitudeNoiseSpec {
    /// No noise (a delay only).
    None(NoNoiseKeys),
    /// Uniform per quaternion component.
    Uniform(SigmaNoiseKeys),
    /// Gaussian per quaternion component.
    Gaussian(SigmaNoiseKeys),
    /// The adversarial flip.
    Adversarial(AdversarialNoiseKeys),
}

impl AttitudeNoiseSpec {
    /// Which noise.
    pub fn kind(&self) -> AttitudeNoiseKind {
        match self {
            Self::None(_) => AttitudeNoiseKind::None,
            Self::Uniform(_) => AttitudeNoiseKind::Uniform,
            Self::Gaussian(_) => AttitudeNoiseKind::Gaussian,
            Self::Adversarial(_) => AttitudeNoiseKind::Adversarial,
        }
    }

    /// `sigma` (uniform, gaussian), if given.
    pub fn sigma(&self) -> Option<f64> {
        match self {
            Self::Uniform(k) | Self::Gaussian(k) => k.sigma,
            _ => None,
        }
    }

    /// The measurement delay \[s\], if given.
    pub fn delay_s(&self) -> Option<f64> {
        match self {
            Self::None(k) => k.delay_s,
            Self::Uniform(k) | Self::Gaussian(k) => k.delay_s,
            Self::Adversarial(k) => k.delay_s,
        }
    }

    /// Validate into a noise model: every key but `delay_s` checked, defaults filled in;
    /// problems name `noise.attitude.KEY`.
    pub fn noise(&self) -> Result<AttitudeNoise, Problem> {
        let sigma = |k: &SigmaNoiseKeys| {
            non_negative(
                "noise.attitude.sigma",
                k.sigma
                    .ok_or_else(|| problem("noise.attitude.sigma", "missing"))?,
            )
        };
        Ok(match self {
            Self::None(_) => AttitudeNoise::None,
            Self::Uniform(k) => AttitudeNoise::Uniform { sigma: sigma(k)? },
            Self::Gaussian(k) => AttitudeNoise::Gaussian { sigma: sigma(k)? },
            Self::Adversarial(k) => {
                let alpha = non_negative("noise.attitude.alpha", k.alpha.unwrap_or(0.1))?;
                if alpha > 1.0 {
                    return Err(problem(
                        "noise.attitude.alpha",
                        format!("must be <= 1 (got {alpha})"),
                    ));
                }
                AttitudeNoise::Adversarial {
                    alpha,
                    lambda: non_negative("noise.attitude.lambda_s", k.lambda_s.unwrap_or(0.1))?,
                }
            }
        })
    }
}

impl EntryVariant for AttitudeNoiseKind {
    fn all() -> &'static [Self] {
        &Self::ALL
    }

    fn keys(&self) -> &'static [&'static str] {
        AttitudeNoiseKind::keys(self)
    }

    fn refusal(&self, key: &str) -> String {
        AttitudeNoiseKind::refusal(self, key)
    }
}

impl<'de> Deserialize<'de> for AttitudeNoiseSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let mut entry = toml::Table::deserialize(deserializer)?;
        let kind: AttitudeNoiseKind = read_tag(&entry, "kind")?;
        check_keys(&entry, kind)?;
        entry.remove("kind");
        Ok(match kind {
            AttitudeNoiseKind::None => Self::None(read_keys(entry)?),
            AttitudeNoiseKind::Uniform => Self::Uniform(read_keys(entry)?),
            AttitudeNoiseKind::Gaussian => Self::Gaussian(read_keys(entry)?),
            AttitudeNoiseKind::Adversarial => Self::Adversarial(read_keys(entry)?),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The key lists the parser checks are the keys serde reads and writes, kind by kind.
    #[test]
    fn every_kind_lists_exactly_its_serde_keys() {
        for kind in AttitudeNoiseKind::ALL {
            for key in kind.keys() {
                if *key == "kind" {
                    continue;
                }
                let mut entry = toml::Table::new();
                entry.insert("kind".into(), kind.name().into());
                entry.insert((*key).into(), 0.004.into());
                let spec: AttitudeNoiseSpec = toml::Value::Table(entry)
                    .try_into()
                    .unwrap_or_else(|e| panic!("{kind:?}.{key}: {e}"));
                assert_eq!(spec.kind(), kind);
                let back = toml::Value::try_from(spec).unwrap();
                assert_eq!(back.get("kind").and_then(|v| v.as_str()), Some(kind.name()));
                assert_eq!(
                    back.get(key).and_then(|v| v.as_float()),
                    Some(0.004),
                    "{kind:?}.{key} is read and written"
                );
            }
        }
    }

    /// Every key written back, in the file's order kind, sigma, alpha, lambda_s, delay_s.
    #[test]
    fn keys_are_written_in_the_file_order() {
        let text = "kind = \"adversarial\"\nalpha = 0.2\nlambda_s = 0.05\ndelay_s = 0.004\n";
        let spec: AttitudeNoiseSpec = toml::from_str(text).unwrap();
        assert_eq!(toml::to_string(&spec).unwrap(), text);
        let text = "kind = \"gaussian\"\nsigma = 0.1\ndelay_s = 0.004\n";
        let spec: AttitudeNoiseSpec = toml::from_str(text).unwrap();
        assert_eq!(toml::to_string(&spec).unwrap(), text);
        let spec: AttitudeNoiseSpec = toml::from_str("kind = \"none\"").unwrap();
        assert_eq!(toml::to_string(&spec).unwrap(), "kind = \"none\"\n");
    }

    #[test]
    fn refusals_name_the_kinds_that_have_the_key() {
        assert_eq!(
            AttitudeNoiseKind::None.refusal("sigma"),
            "not a parameter of kind = \"none\" (only \"uniform\" or \"gaussian\" take it)"
        );
        assert_eq!(
            AttitudeNoiseKind::Gaussian.refusal("lambda_s"),
            "not a parameter of kind = \"gaussian\" (only \"adversarial\" takes it)"
        );
    }
}
