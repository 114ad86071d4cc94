//! Scenarios: the TOML file model (serde, unknown keys rejected) and its validation into a
//! [`Scenario`] the engine runs. Degrees appear only here, at the edge (`*_deg` keys); every
//! key carries its unit in its name.
//!
//! ```toml
//! name = "yaw180_noise"
//! duration_s = 3.0
//! seed = 1
//! [rates]                 # Hz; plant_hz must be a multiple of the loop rates
//! plant_hz = 1000         # default 1000
//! rate_loop_hz = 1000     # default 1000
//! attitude_loop_hz = 250  # default 250 (also the attitude sensor's rate)
//! [plant]
//! kind = "antx_attitude"  # kinematic | rigid_body | antx_attitude
//! [initial]
//! attitude_euler_deg = [0, 0, 0]   # roll, pitch, yaw (ZYX); or attitude_quat_wxyz
//! [reference]
//! kind = "hold"                    # hold | sinusoidal_rate
//! attitude_euler_deg = [0, 0, -180]
//! [noise.attitude]
//! kind = "uniform"                 # none | uniform | gaussian | adversarial
//! sigma = 0.0349
//! [[controllers]]
//! kind = "baseline"                # baseline | hybrid | continuous | mayhew | hybrid_pid_like | antx_hybrid_pid
//! [[controllers]]
//! kind = "hybrid"
//! delta = 0.11
//! ```
//!
//! Defaults are the ANT-X values (parameters, rates) and, for controller
//! gains, the thesis' (see [`ControllerSpec`]).

use crate::control::registry::{
    ControllerSetup, ControllerSpec, ExternalKeys, ExternalLevel, controller, unique_labels,
};
use crate::control::timing::Timing;
use crate::fields::{Problem, non_negative, problem, vector3};
use crate::model::disturbance::Disturbances;
use crate::model::disturbance_spec::DisturbanceContext;
use crate::model::plant::{Plant, PlantState};
use crate::model::quadrotor::Quadrotor;
use crate::model::sensors::SensorConfig;
use crate::setpoint::reference::AttitudeReference;
use crate::setpoint::trajectory::Trajectory;
use error::parse_file;
use hybrid_core::position::{GRAVITY, PositionConfig};
use hybrid_core::quat::from_euler_zyx;
use hybrid_core::reference::ReferenceFilterConfig;
use std::path::Path;
use validate::*;

mod error;
mod file;
mod overrides;
mod validate;

pub use error::ScenarioError;
pub(crate) use error::parse_toml;
pub use file::*;
pub use overrides::set_path;

/// Where the attitude controllers' setpoint comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SetpointSource {
    /// An attitude reference (attitude plants).
    Attitude(AttitudeReference),
    /// A trajectory through PX4's position loop (the quadrotor).
    Position {
        /// The position and yaw setpoints.
        trajectory: Trajectory,
        /// The position loop.
        control: PositionConfig<f64>,
    },
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The file it came from, as parsed (stored in logs so a log reproduces its run).
    pub file: ScenarioFile,
    /// Schedule.
    pub timing: Timing,
    /// The plant.
    pub plant: Plant,
    /// Initial plant state.
    pub initial: PlantState,
    /// Where the attitude setpoint comes from.
    pub source: SetpointSource,
    /// The S^3 reference filter on the attitude setpoint, if on.
    pub filter: Option<ReferenceFilterConfig<f64>>,
    /// Position metrics ignore the first this many seconds.
    pub transient_s: f64,
    /// Sensors.
    pub sensors: SensorConfig,
    /// Disturbances and faults (none by default).
    pub disturbances: Disturbances,
    /// The plant as simulated: [`Self::plant`] with the model mismatch of
    /// `[disturbances.mismatch]` applied (equal to it without one). The controllers, the
    /// mixer and the position loop's hover thrust keep [`Self::plant`], the nominal one.
    pub actual_plant: Plant,
    /// The controllers.
    pub controllers: Vec<ControllerSetup>,
}

impl Scenario {
    /// Load and validate a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            file: file.clone(),
            source,
        })?;
        Self::from_toml_named(&text, &file)
    }

    /// Parse and validate TOML text (errors name the file as `<string>`).
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        Self::from_toml_named(text, "<string>")
    }

    /// Parse and validate TOML text, naming it `file` in errors.
    pub fn from_toml_named(text: &str, file: &str) -> Result<Self, ScenarioError> {
        let parsed = parse_file(text).map_err(|message| ScenarioError::Parse {
            file: file.to_string(),
            message,
        })?;
        Self::from_file(parsed).map_err(|p| ScenarioError::Invalid {
            file: file.to_string(),
            field: p.field,
            reason: p.reason,
        })
    }

    /// Validate an already-parsed file model.
    pub fn from_file_model(file: ScenarioFile) -> Result<Self, ScenarioError> {
        Self::from_file(file).map_err(|p| ScenarioError::Invalid {
            file: "<model>".to_string(),
            field: p.field,
            reason: p.reason,
        })
    }

    /// The same scenario with another seed.
    pub fn with_seed(&self, seed: u64) -> Self {
        let mut s = self.clone();
        s.file.seed = seed;
        s
    }

    /// The scenario with `overrides` applied: each a dotted path into its TOML structure
    /// (`duration_s`, `noise.attitude.sigma`, `controllers[1].delta`) and a value; the
    /// result is validated like a file, errors naming `file` and the path.
    pub fn with_overrides<'a>(
        &self,
        overrides: impl IntoIterator<Item = (&'a str, toml::Value)>,
        file: &str,
    ) -> Result<Self, ScenarioError> {
        let internal = |message: String| ScenarioError::Parse {
            file: file.to_string(),
            message,
        };
        let mut tree = toml::Value::try_from(&self.file).map_err(|e| internal(e.to_string()))?;
        for (path, value) in overrides {
            set_path(&mut tree, path, value).map_err(|reason| ScenarioError::Invalid {
                file: file.to_string(),
                field: path.to_string(),
                reason,
            })?;
        }
        let text = toml::to_string(&tree).map_err(|e| internal(e.to_string()))?;
        Self::from_toml_named(&text, file).map_err(|e| match e {
            // positions in the generated text would point nowhere the user wrote
            ScenarioError::Parse { file, message } => ScenarioError::Parse {
                file,
                message: match message.find(" (line ") {
                    Some(at) => message[..at].to_string(),
                    None => message,
                },
            },
            other => other,
        })
    }

    /// The scenario with an external controller labelled `label` at `level` (a new
    /// `[[controllers]]` entry at the end, its inner loops at their defaults), or the
    /// scenario as it is when it already has an external entry of that label and level. A
    /// built-in controller of that label, or an external one at another level, is refused
    /// naming the entry.
    pub fn with_external(&self, label: &str, level: ExternalLevel) -> Result<Self, ScenarioError> {
        let invalid = |field: String, reason: String| ScenarioError::Invalid {
            file: self.file.name.clone(),
            field,
            reason,
        };
        if let Some(i) = self.controllers.iter().position(|c| c.label == label) {
            let c = &self.controllers[i];
            return match crate::sim::lanes::level_of(c.kind, &c.config) {
                Some(l) if l == level => Ok(self.clone()),
                Some(l) => Err(invalid(
                    format!("controllers[{i}].level"),
                    format!("is `{l}`, but the controller bound to `{label}` commands `{level}`"),
                )),
                None => Err(invalid(
                    format!("controllers[{i}].label"),
                    format!(
                        "`{label}` is a built-in controller ({}): give the external one another label",
                        c.kind
                    ),
                )),
            };
        }
        if label.trim().is_empty() {
            return Err(invalid("label".into(), "must not be empty".into()));
        }
        let mut file = self.file.clone();
        file.controllers
            .push(ControllerSpec::External(ExternalKeys {
                label: Some(label.to_string()),
                level: Some(level),
                ..ExternalKeys::default()
            }));
        Self::from_file(file).map_err(|p| invalid(p.field, p.reason))
    }

    /// The seed.
    pub fn seed(&self) -> u64 {
        self.file.seed
    }

    /// The scenario as TOML (what was loaded, normalized).
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.file).unwrap_or_default()
    }

    fn from_file(file: ScenarioFile) -> Result<Self, Problem> {
        crate::fields::path_name("name", &file.name, "the default log, runs/NAME.mcap")?;
        let timing = timing(&file)?;
        let plant = file.plant.plant()?;
        let mut initial = PlantState::new(
            attitude(
                "initial",
                file.initial.attitude_euler_deg,
                file.initial.attitude_quat_wxyz,
                true,
            )?,
            vector3(
                "initial.rate_rad_s",
                file.initial.rate_rad_s.unwrap_or([0.0; 3]),
            )?,
        );
        let source = setpoint_source(&file, &plant, &mut initial)?;
        let filter = file
            .attitude_filter
            .map(|f| filter_config(&f))
            .transpose()?;
        let transient_s = non_negative("transient_s", file.transient_s.unwrap_or(0.0))?;
        let sensors = sensors(&file.noise, &timing)?;
        let disturbances = match &file.disturbances {
            Some(spec) => spec.disturbances(&disturbance_context(&plant, &initial, &timing))?,
            None => Disturbances::default(),
        };
        let actual_plant = plant.with_mismatch(&disturbances.mismatch);
        if file.controllers.is_empty() {
            return Err(problem("controllers", "at least one controller is needed"));
        }
        let mut controllers = Vec::with_capacity(file.controllers.len());
        for (i, spec) in file.controllers.iter().enumerate() {
            let setup = controller(i, spec, &plant, &timing)?;
            controllers.push(setup);
        }
        unique_labels(&mut controllers);
        Ok(Self {
            file,
            timing,
            plant,
            initial,
            source,
            filter,
            transient_s,
            sensors,
            disturbances,
            actual_plant,
            controllers,
        })
    }
}

/// What `[disturbances]` is checked against.
fn disturbance_context(plant: &Plant, initial: &PlantState, timing: &Timing) -> DisturbanceContext {
    let (quadrotor, has_drag) = match plant {
        Plant::Quadrotor(q) => {
            let p = &q.params;
            (
                true,
                p.linear_drag.iter().any(|d| *d != 0.0) || p.rotor_drag > 0.0 || p.body_drag > 0.0,
            )
        }
        _ => (false, false),
    };
    DisturbanceContext {
        quadrotor,
        has_dynamics: !matches!(plant, Plant::Kinematic),
        has_motors: !matches!(plant, Plant::Kinematic | Plant::RigidBody { .. }),
        has_drag,
        start_height_m: -initial.position.z,
        dt: timing.dt(),
    }
}

/// What the attitude controllers follow: a quadrotor's `[trajectory]` through its position
/// loop (the initial state then starts on the trajectory, level, rotors at hover), or an
/// attitude plant's `[reference]`; the other plant's keys refused.
fn setpoint_source(
    file: &ScenarioFile,
    plant: &Plant,
    initial: &mut PlantState,
) -> Result<SetpointSource, Problem> {
    match (plant, file.reference, file.trajectory) {
        (Plant::Quadrotor(quad), None, Some(t)) => {
            let trajectory = trajectory(&t)?;
            start_on_trajectory(file, quad, &trajectory, initial)?;
            Ok(SetpointSource::Position {
                trajectory,
                control: position_control(file.position_control.unwrap_or_default(), quad)?,
            })
        }
        (Plant::Quadrotor(_), _, None) => Err(problem(
            "trajectory",
            "missing: a quadrotor follows a [trajectory]",
        )),
        (Plant::Quadrotor(_), Some(_), _) => Err(problem(
            "reference",
            "a quadrotor follows a [trajectory], not a [reference]",
        )),
        (_, Some(r), None) => {
            for (key, present) in [
                (
                    "initial.position_ned_m",
                    file.initial.position_ned_m.is_some(),
                ),
                (
                    "initial.velocity_ned_m_s",
                    file.initial.velocity_ned_m_s.is_some(),
                ),
                ("position_control", file.position_control.is_some()),
                ("noise.position", file.noise.position.is_some()),
            ] {
                if present {
                    return Err(problem(key, "only for plant kind = \"quadrotor\""));
                }
            }
            Ok(SetpointSource::Attitude(reference(&r)?))
        }
        (_, _, Some(_)) => Err(problem(
            "trajectory",
            "only for plant kind = \"quadrotor\"; attitude plants follow a [reference]",
        )),
        (_, None, None) => Err(problem("reference", "missing: give a [reference]")),
    }
}

/// A quadrotor's initial state on its trajectory: level at the start heading unless an
/// attitude is given, at the start position unless one is given, rotors at the hover speed
/// (hovering is an equilibrium from t = 0).
fn start_on_trajectory(
    file: &ScenarioFile,
    quad: &Quadrotor,
    trajectory: &Trajectory,
    initial: &mut PlantState,
) -> Result<(), Problem> {
    if file.initial.attitude_euler_deg.is_none() && file.initial.attitude_quat_wxyz.is_none() {
        initial.q = from_euler_zyx(0.0, 0.0, trajectory.start().yaw);
    }
    initial.position = match file.initial.position_ned_m {
        Some(p) => vector3("initial.position_ned_m", p)?,
        None => trajectory.start().position,
    };
    initial.velocity = vector3(
        "initial.velocity_ned_m_s",
        file.initial.velocity_ned_m_s.unwrap_or([0.0; 3]),
    )?;
    let hover = quad
        .params
        .rotor_speed_for(quad.params.mass * GRAVITY / 4.0);
    initial.rotor_speed = [hover; 4];
    Ok(())
}
