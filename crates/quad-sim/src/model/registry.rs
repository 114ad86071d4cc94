//! The plant registry: every plant a scenario can name, declared once. A plant is a
//! [`PlantModel`] (its `kind` and, for ANT-X, its `model`), a variant of [`PlantSpec`] with
//! its own file keys (a key of another plant refused naming the plants that have it), and
//! one arm of [`PlantSpec::plant`] (its validation into a [`Plant`], defaults the ANT-X
//! values of the thesis and the lab's identification).

use crate::fields::{
    EntryVariant, MatrixSpec, Problem, check_keys, keyed_error, non_negative, positive, problem,
    read_keys, read_tag, spd, vector3,
};
use crate::model::plant::{
    ANTX_ACTUATOR_TIME_CONSTANT, ANTX_INERTIA_DIAG, ANTX_MOMENT_GAIN, ANTX_RATE_DAMPING,
    ANTX_TORQUE_MAX, IdentifiedAxes, Inertia, Plant,
};
use crate::model::quadrotor::{ANTX_QUADROTOR_INERTIA_DIAG, Quadrotor, QuadrotorParams};
use hybrid_core::nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Deserializer, Serialize};

/// The longest input delay a scenario may give the identified ANT-X model [rate-loop
/// samples] (1 s at 1 kHz: far past any loop's delay margin).
pub const MAX_INPUT_DELAY_SAMPLES: u32 = 1000;

/// Which plant (the `kind` key of `[plant]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantKind {
    /// Attitude kinematics driven by body rate.
    Kinematic,
    /// Rigid body driven by torque.
    RigidBody,
    /// ANT-X attitude plant driven by normalized moments (its `model` says which).
    AntxAttitude,
    /// The full 6-DOF quadrotor with motors, mixer and PX4's position loop.
    Quadrotor,
}

/// Which model of the ANT-X attitude plant (`[plant] model`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AntxModel {
    /// The lab's identified axis model `omega_dot = M omega + B u(t - d)` (the default).
    #[default]
    Identified,
    /// Our earlier stand-in: actuator lag, `tau = diag(tau_max) u`, rigid body with `J` of
    /// (3.7).
    Physical,
}

impl AntxModel {
    /// The snake_case name used in files.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Identified => "identified",
            Self::Physical => "physical",
        }
    }
}

/// One plant of the registry: a `kind` and, for ANT-X, a `model`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlantModel {
    /// `kind = "kinematic"`.
    Kinematic,
    /// `kind = "rigid_body"`.
    RigidBody,
    /// `kind = "antx_attitude"`, `model = "identified"` (the default model).
    AntxIdentified,
    /// `kind = "antx_attitude"`, `model = "physical"`.
    AntxPhysical,
    /// `kind = "quadrotor"`.
    Quadrotor,
}

impl PlantModel {
    /// Every plant.
    pub const ALL: [Self; 5] = [
        Self::Kinematic,
        Self::RigidBody,
        Self::AntxIdentified,
        Self::AntxPhysical,
        Self::Quadrotor,
    ];

    /// Its `kind`.
    pub fn kind(&self) -> PlantKind {
        match self {
            Self::Kinematic => PlantKind::Kinematic,
            Self::RigidBody => PlantKind::RigidBody,
            Self::AntxIdentified | Self::AntxPhysical => PlantKind::AntxAttitude,
            Self::Quadrotor => PlantKind::Quadrotor,
        }
    }

    /// Its ANT-X `model`, if it is one.
    pub fn antx_model(&self) -> Option<AntxModel> {
        match self {
            Self::AntxIdentified => Some(AntxModel::Identified),
            Self::AntxPhysical => Some(AntxModel::Physical),
            _ => None,
        }
    }

    /// Its file keys, the tags (`kind`, `model`) first.
    pub fn keys(&self) -> &'static [&'static str] {
        match self {
            Self::Kinematic => &["kind"],
            Self::RigidBody => &["kind", "inertia_kg_m2"],
            Self::AntxIdentified => &[
                "kind",
                "model",
                "rate_damping_1_s",
                "moment_gain_rad_s2",
                "input_delay_samples",
            ],
            Self::AntxPhysical => &[
                "kind",
                "model",
                "inertia_kg_m2",
                "torque_max_n_m",
                "actuator_time_constant_s",
            ],
            Self::Quadrotor => &[
                "kind",
                "rate_damping_1_s",
                "inertia_kg_m2",
                "mass_kg",
                "arm_length_m",
                "thrust_max_n",
                "yaw_moment_ratio_m",
                "motor_time_constant_s",
                "rotor_speed_max_rad_s",
                "linear_drag_kg_s",
                "rotor_drag_kg_s",
                "body_drag_kg_m",
            ],
        }
    }

    fn of(kind: PlantKind, model: AntxModel) -> Self {
        match (kind, model) {
            (PlantKind::Kinematic, _) => Self::Kinematic,
            (PlantKind::RigidBody, _) => Self::RigidBody,
            (PlantKind::AntxAttitude, AntxModel::Identified) => Self::AntxIdentified,
            (PlantKind::AntxAttitude, AntxModel::Physical) => Self::AntxPhysical,
            (PlantKind::Quadrotor, _) => Self::Quadrotor,
        }
    }

    fn has(&self, key: &str) -> bool {
        self.keys().contains(&key)
    }

    /// Why `key`, a key of other plants, is refused on this one.
    fn refusal(&self, key: &str) -> String {
        match (self, key) {
            (Self::Kinematic, "inertia_kg_m2") => "a kinematic plant has no inertia".into(),
            (Self::AntxIdentified, "inertia_kg_m2") => {
                "the identified ANT-X model has no inertia (only model = \"physical\" has one)"
                    .into()
            }
            _ => {
                let holders: Vec<Self> = Self::ALL.into_iter().filter(|p| p.has(key)).collect();
                match holders.iter().find(|p| p.kind() == self.kind()) {
                    // Another model of this kind has it.
                    Some(other) => format!(
                        "only for model = \"{}\" (this plant's model is \"{}\")",
                        other.antx_model().unwrap_or_default().name(),
                        self.antx_model().unwrap_or_default().name()
                    ),
                    None => format!("only for kind = {}", describe(&holders)),
                }
            }
        }
    }
}

/// `"a"`, `"a" or "b"`, `"a", "b" or "c"`: the kinds of `plants`, with the ANT-X model when
/// only one of its models is among them.
fn describe(plants: &[PlantModel]) -> String {
    let mut kinds: Vec<String> = Vec::new();
    for p in plants {
        let name = serde_name(p.kind());
        let models = plants.iter().filter(|q| q.kind() == p.kind()).count();
        let text = match p.antx_model() {
            Some(m) if models == 1 => format!("\"{name}\" (model = \"{}\")", m.name()),
            _ => format!("\"{name}\""),
        };
        if !kinds.contains(&text) {
            kinds.push(text);
        }
    }
    match kinds.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    }
}

fn serde_name(kind: PlantKind) -> &'static str {
    match kind {
        PlantKind::Kinematic => "kinematic",
        PlantKind::RigidBody => "rigid_body",
        PlantKind::AntxAttitude => "antx_attitude",
        PlantKind::Quadrotor => "quadrotor",
    }
}

// ------------------------------------------------------------------ file keys, per plant

/// `model = "identified"` (optional: the default model).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IdentifiedTag {
    /// The only value.
    Identified,
}

/// `model = "physical"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PhysicalTag {
    /// The only value.
    Physical,
}

/// `kind = "kinematic"`: no keys.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KinematicKeys {}

/// `kind = "rigid_body"`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidBodyKeys {
    /// Inertia [kg m^2] (required).
    pub inertia_kg_m2: Option<MatrixSpec>,
}

/// `kind = "antx_attitude"`, identified model: per body axis
/// `omega_dot = -d omega + B u(t - delay)`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentifiedKeys {
    /// `model = "identified"`, or absent.
    pub model: Option<IdentifiedTag>,
    /// Rate damping `d = -M >= 0` per body axis \[1/s\], default the identified 2.6478 on
    /// each axis (yaw: our assumption).
    pub rate_damping_1_s: Option<[f64; 3]>,
    /// Moment effectiveness `B` per axis [rad/s^2 per unit normalized moment], default
    /// (450.71, 450.71, 163.9) (yaw: our assumption).
    pub moment_gain_rad_s2: Option<[f64; 3]>,
    /// Input delay [rate-loop samples], default 1.
    pub input_delay_samples: Option<u32>,
}

/// `kind = "antx_attitude"`, `model = "physical"`: our earlier stand-in.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicalKeys {
    /// `model = "physical"`.
    pub model: PhysicalTag,
    /// Inertia [kg m^2], default ANT-X's (3.7).
    pub inertia_kg_m2: Option<MatrixSpec>,
    /// Torque for a unit normalized moment [N m], default (0.166, 0.166, 0.047).
    pub torque_max_n_m: Option<[f64; 3]>,
    /// Actuator time constant \[s\], default 0.02.
    pub actuator_time_constant_s: Option<f64>,
}

/// `kind = "quadrotor"`: the ANT-X airframe unless said otherwise.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadrotorKeys {
    /// Angular damping per body axis \[1/s\] (the torque `-J (d (.) omega)`), default the
    /// identified 2.6478.
    pub rate_damping_1_s: Option<[f64; 3]>,
    /// Inertia [kg m^2], default `diag(3.58e-4, 3.76e-4, 7.25e-4)`
    /// ([`QuadrotorParams::antx`]).
    pub inertia_kg_m2: Option<MatrixSpec>,
    /// Mass \[kg\], default 0.24.
    pub mass_kg: Option<f64>,
    /// Centre-to-rotor arm \[m\], default 0.08.
    pub arm_length_m: Option<f64>,
    /// Thrust per motor at full speed \[N\], default 1.47.
    pub thrust_max_n: Option<f64>,
    /// `K_Q / K_T` \[m\], default 0.016.
    pub yaw_moment_ratio_m: Option<f64>,
    /// Motor speed time constant \[s\], default 0.03.
    pub motor_time_constant_s: Option<f64>,
    /// Largest rotor speed \[rad/s\], default 2000.
    pub rotor_speed_max_rad_s: Option<f64>,
    /// Linear drag per NED axis \[kg/s\] on the velocity relative to the air, default zero.
    pub linear_drag_kg_s: Option<[f64; 3]>,
    /// Linear rotor drag in the rotor plane \[kg/s\], default zero.
    pub rotor_drag_kg_s: Option<f64>,
    /// Quadratic body drag `rho C_d A / 2` \[kg/m\], default zero.
    pub body_drag_kg_m: Option<f64>,
}

/// The ANT-X attitude plant's two models.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum AntxSpec {
    /// The identified model (the default).
    Identified(IdentifiedKeys),
    /// The physical stand-in.
    Physical(PhysicalKeys),
}

/// `[plant]`, tagged by `kind` (and `model` for ANT-X); each plant has its own keys.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum PlantSpec {
    /// Attitude kinematics.
    Kinematic(KinematicKeys),
    /// A rigid body.
    RigidBody(RigidBodyKeys),
    /// The ANT-X attitude plant.
    AntxAttitude(AntxSpec),
    /// The full quadrotor.
    Quadrotor(QuadrotorKeys),
}

impl PlantSpec {
    /// Which plant.
    pub fn model(&self) -> PlantModel {
        match self {
            Self::Kinematic(_) => PlantModel::Kinematic,
            Self::RigidBody(_) => PlantModel::RigidBody,
            Self::AntxAttitude(AntxSpec::Identified(_)) => PlantModel::AntxIdentified,
            Self::AntxAttitude(AntxSpec::Physical(_)) => PlantModel::AntxPhysical,
            Self::Quadrotor(_) => PlantModel::Quadrotor,
        }
    }

    /// Its `kind`.
    pub fn kind(&self) -> PlantKind {
        self.model().kind()
    }

    /// Validate into a plant: every key checked, defaults filled in; problems name
    /// `plant.KEY`.
    pub fn plant(&self) -> Result<Plant, Problem> {
        match self {
            Self::Kinematic(_) => Ok(Plant::Kinematic),
            Self::RigidBody(k) => Ok(Plant::RigidBody {
                inertia: inertia(k.inertia_kg_m2, None)?,
            }),
            Self::AntxAttitude(AntxSpec::Identified(k)) => identified(k),
            Self::AntxAttitude(AntxSpec::Physical(k)) => physical(k),
            Self::Quadrotor(k) => quadrotor(k),
        }
    }
}

impl EntryVariant for PlantModel {
    fn all() -> &'static [Self] {
        &Self::ALL
    }

    fn keys(&self) -> &'static [&'static str] {
        PlantModel::keys(self)
    }

    fn refusal(&self, key: &str) -> String {
        PlantModel::refusal(self, key)
    }
}

impl<'de> Deserialize<'de> for PlantSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let mut entry = toml::Table::deserialize(deserializer)?;
        let kind: PlantKind = read_tag(&entry, "kind")?;
        let model = match entry.get("model") {
            Some(_) if kind == PlantKind::AntxAttitude => read_tag(&entry, "model")?,
            Some(_) => {
                return Err(keyed_error("model", "only for kind = \"antx_attitude\""));
            }
            None => AntxModel::default(),
        };
        let plant = PlantModel::of(kind, model);
        check_keys(&entry, plant)?;
        entry.remove("kind");
        Ok(match plant {
            PlantModel::Kinematic => Self::Kinematic(read_keys(entry)?),
            PlantModel::RigidBody => Self::RigidBody(read_keys(entry)?),
            PlantModel::AntxIdentified => {
                Self::AntxAttitude(AntxSpec::Identified(read_keys(entry)?))
            }
            PlantModel::AntxPhysical => Self::AntxAttitude(AntxSpec::Physical(read_keys(entry)?)),
            PlantModel::Quadrotor => Self::Quadrotor(read_keys(entry)?),
        })
    }
}

// ------------------------------------------------------------------ validation, per plant

fn inertia(m: Option<MatrixSpec>, default: Option<[f64; 3]>) -> Result<Inertia, Problem> {
    let key = "plant.inertia_kg_m2";
    let m = match (m, default) {
        (Some(m), _) => spd(key, &m)?,
        (None, Some(d)) => Matrix3::from_diagonal(&Vector3::from(d)),
        (None, None) => return Err(problem(key, "missing (required for this plant)")),
    };
    Inertia::new(m).ok_or_else(|| problem(key, "must be symmetric positive-definite"))
}

/// A vector of `plant.KEY`, each component checked by `check`.
fn per_axis(
    key: &str,
    v: [f64; 3],
    check: fn(&str, f64) -> Result<f64, Problem>,
) -> Result<Vector3<f64>, Problem> {
    let v = vector3(&format!("plant.{key}"), v)?;
    for i in 0..3 {
        check(&format!("plant.{key}[{i}]"), v[i])?;
    }
    Ok(v)
}

fn identified(k: &IdentifiedKeys) -> Result<Plant, Problem> {
    let d = IdentifiedAxes::antx();
    let damping = per_axis(
        "rate_damping_1_s",
        k.rate_damping_1_s.unwrap_or(ANTX_RATE_DAMPING),
        non_negative,
    )?;
    let moment_gain = per_axis(
        "moment_gain_rad_s2",
        k.moment_gain_rad_s2.unwrap_or(ANTX_MOMENT_GAIN),
        positive,
    )?;
    let input_delay_samples = k.input_delay_samples.unwrap_or(d.input_delay_samples);
    if input_delay_samples > MAX_INPUT_DELAY_SAMPLES {
        return Err(problem(
            "plant.input_delay_samples",
            format!(
                "at most {MAX_INPUT_DELAY_SAMPLES} rate-loop samples (got {input_delay_samples})"
            ),
        ));
    }
    Ok(Plant::AntxIdentified(IdentifiedAxes::with_authority(
        damping,
        moment_gain,
        input_delay_samples,
    )))
}

fn physical(k: &PhysicalKeys) -> Result<Plant, Problem> {
    let torque_max = per_axis(
        "torque_max_n_m",
        k.torque_max_n_m.unwrap_or(ANTX_TORQUE_MAX),
        positive,
    )?;
    Ok(Plant::AntxPhysical {
        inertia: inertia(k.inertia_kg_m2, Some(ANTX_INERTIA_DIAG))?,
        torque_max,
        actuator_time_constant: positive(
            "plant.actuator_time_constant_s",
            k.actuator_time_constant_s
                .unwrap_or(ANTX_ACTUATOR_TIME_CONSTANT),
        )?,
    })
}

fn quadrotor(k: &QuadrotorKeys) -> Result<Plant, Problem> {
    let d = QuadrotorParams::antx();
    let mut params = QuadrotorParams {
        mass: positive("plant.mass_kg", k.mass_kg.unwrap_or(d.mass))?,
        inertia: inertia(k.inertia_kg_m2, Some(ANTX_QUADROTOR_INERTIA_DIAG))?,
        mixer: d.mixer,
        motor_time_constant: positive(
            "plant.motor_time_constant_s",
            k.motor_time_constant_s.unwrap_or(d.motor_time_constant),
        )?,
        rotor_speed_max: positive(
            "plant.rotor_speed_max_rad_s",
            k.rotor_speed_max_rad_s.unwrap_or(d.rotor_speed_max),
        )?,
        linear_drag: vector3(
            "plant.linear_drag_kg_s",
            k.linear_drag_kg_s.unwrap_or([0.0; 3]),
        )?,
        rotor_drag: non_negative("plant.rotor_drag_kg_s", k.rotor_drag_kg_s.unwrap_or(0.0))?,
        body_drag: non_negative("plant.body_drag_kg_m", k.body_drag_kg_m.unwrap_or(0.0))?,
        angular_damping: vector3(
            "plant.rate_damping_1_s",
            k.rate_damping_1_s.unwrap_or(ANTX_RATE_DAMPING),
        )?,
    };
    for i in 0..3 {
        non_negative(
            &format!("plant.linear_drag_kg_s[{i}]"),
            params.linear_drag[i],
        )?;
        non_negative(
            &format!("plant.rate_damping_1_s[{i}]"),
            params.angular_damping[i],
        )?;
    }
    params.mixer.arm_length_m = positive(
        "plant.arm_length_m",
        k.arm_length_m.unwrap_or(d.mixer.arm_length_m),
    )?;
    params.mixer.thrust_max_n = positive(
        "plant.thrust_max_n",
        k.thrust_max_n.unwrap_or(d.mixer.thrust_max_n),
    )?;
    params.mixer.yaw_moment_ratio_m = positive(
        "plant.yaw_moment_ratio_m",
        k.yaw_moment_ratio_m.unwrap_or(d.mixer.yaw_moment_ratio_m),
    )?;
    if params.hover_thrust() >= 1.0 {
        return Err(problem(
            "plant.thrust_max_n",
            format!(
                "4 motors of {} N cannot lift {} kg",
                params.mixer.thrust_max_n, params.mass
            ),
        ));
    }
    let quad = Quadrotor::new(params)
        .ok_or_else(|| problem("plant.arm_length_m", "the mixer rejects this geometry"))?;
    Ok(Plant::Quadrotor(quad))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The key lists the parser checks are the keys serde reads and writes, plant by plant.
    #[test]
    fn every_plant_lists_exactly_its_serde_keys() {
        for plant in PlantModel::ALL {
            for key in plant.keys() {
                let mut entry = toml::Table::new();
                entry.insert("kind".into(), serde_name(plant.kind()).into());
                if let Some(m) = plant.antx_model() {
                    entry.insert("model".into(), m.name().into());
                }
                let value: toml::Value = match *key {
                    "kind" | "model" => continue,
                    "input_delay_samples" => 1.into(),
                    "inertia_kg_m2"
                    | "mass_kg"
                    | "arm_length_m"
                    | "thrust_max_n"
                    | "yaw_moment_ratio_m"
                    | "motor_time_constant_s"
                    | "rotor_speed_max_rad_s"
                    | "actuator_time_constant_s"
                    | "rotor_drag_kg_s"
                    | "body_drag_kg_m" => 0.5.into(),
                    _ => toml::Value::Array(vec![1.0.into(); 3]),
                };
                entry.insert((*key).into(), value);
                let spec: PlantSpec = toml::Value::Table(entry)
                    .try_into()
                    .unwrap_or_else(|e| panic!("{plant:?}.{key}: {e}"));
                assert_eq!(spec.model(), plant);
                let back = toml::Value::try_from(spec).unwrap();
                assert!(
                    back.get(key).is_some(),
                    "{plant:?}.{key} is read and written"
                );
            }
        }
    }

    #[test]
    fn refusals_name_the_plants_that_have_the_key() {
        assert_eq!(
            PlantModel::Kinematic.refusal("rate_damping_1_s"),
            "only for kind = \"antx_attitude\" (model = \"identified\") or \"quadrotor\""
        );
        assert_eq!(
            PlantModel::AntxPhysical.refusal("rate_damping_1_s"),
            "only for model = \"identified\" (this plant's model is \"physical\")"
        );
        assert_eq!(
            PlantModel::RigidBody.refusal("mass_kg"),
            "only for kind = \"quadrotor\""
        );
    }
}
