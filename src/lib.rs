//! tilth: simulation of battery-electric agricultural robots pulling a tine harrow over
//! deformable soil. `sim` is the pure simulation core.

pub mod api;
pub mod cli;
pub mod dashboard;
pub mod field;
pub mod jobs;
pub mod plots;
pub mod sim;
pub mod store;
pub mod study;
