//! The integration suite, one binary (CI links candle and polars once).

mod common;

mod analysis;
mod determinism;
mod docs;
mod manifest_validation;
mod pendulum_oracle;
mod resume;
