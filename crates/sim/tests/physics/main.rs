//! The physics behaviour tests of pead-sim, one module per subject, built as one test binary
//! (each integration-test file is a crate of its own, linked with the release profile's LTO:
//! one binary instead of ten saved minutes of every fresh build).

mod common;

mod chamfer;
mod contact;
mod contact_filter;
mod determinism;
mod initial_error;
mod insertion;
mod plant;
mod sensor;
mod sensor_model;
mod vec_errors;
