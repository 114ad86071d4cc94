//! The vehicle and what measures it: the plants (kinematic, rigid body, the ANT-X attitude
//! plant, the full quadrotor), the rigid-body integrator they share, and the sensors with
//! their noise models, the disturbances and faults. Nothing here knows about controllers or scenarios.

pub mod disturbance;
pub mod disturbance_spec;
pub mod noise_spec;
pub mod plant;
pub mod quadrotor;
pub mod registry;
pub mod rigid_body;
pub mod sensors;
pub mod turbulence;
