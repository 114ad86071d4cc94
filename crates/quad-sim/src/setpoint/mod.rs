//! What the vehicle is asked to follow: attitude references (attitude plants) and position
//! trajectories (the quadrotor). Pure functions of time.

pub mod reference;
pub mod trajectory;
