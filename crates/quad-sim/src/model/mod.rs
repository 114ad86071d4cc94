//! The vehicle and what measures it: the plants (kinematic, rigid body, the ANT-X attitude
//! plant, the full quadrotor), the rigid-body integrator they share, and the sensors with
//! their noise models. Nothing here knows about controllers or scenarios.

pub mod noise_spec;
pub mod plant;
pub mod quadrotor;
pub mod registry;
pub mod rigid_body;
pub mod sensors;
