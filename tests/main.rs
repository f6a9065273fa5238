//! The integration suite, one binary (CI links candle and polars once).

mod common;

mod analysis;
mod colored_noise_oracle;
mod committed;
mod confirmation;
mod determinism;
mod docs;
mod envs;
mod estimate;
mod experiments;
mod explain;
mod faults;
#[cfg(feature = "mujoco")]
mod half_cheetah_oracle;
mod icem_oracle;
mod info_gain_oracle;
mod manifest_validation;
mod matmul;
mod memory;
mod model;
mod mountain_car_oracle;
mod mppi_oracle;
mod pendulum_oracle;
mod planners;
mod readings;
mod resume;
mod stats_oracle;
mod switches;
mod toy_planner;
mod trajectory;
mod verify;
