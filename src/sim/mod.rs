//! The simulation core: pure (no I/O, no async, no database). It takes a validated
//! [`Scenario`] and returns an [`Outcome`], reporting progress to an [`Observer`] that may
//! cancel the run.
//!
//! One module per physical subsystem; equations cite their section of `MODEL.md`.

pub mod battery;
pub mod body;
pub mod calibrate;
pub mod control;
pub mod energy;
pub mod engine;
pub mod fastmath;
pub mod kinematics;
pub mod model;
pub mod motor_loss;
pub mod nmc_pack;
pub mod outcome;
pub mod patch;
pub mod powertrain;
pub mod presets;
pub mod request;
pub mod rig;
pub mod run;
pub mod scenario;
pub mod schema;
pub mod spec;
pub mod table;
pub mod terrain;
pub mod tine;
pub mod validate;
pub mod wheel_soil;

pub use outcome::{FailureReason, Outcome};
pub use run::{Flow, MODEL_VERSION, Observer, Progress, SimError, Unobserved, simulate};
pub use scenario::Scenario;
