//! The integration tests: one test binary (it links the engine, the app and the web crate
//! once), one module per subject. `cargo test -p quadflat-tests --test integration NAME`
//! runs one of them.

mod cli_contract;
mod cli_leg;
mod cli_nguyen;
mod cli_sweep;
mod crazyflie;
mod determinism;
mod digests;
mod euler_flatness;
mod export_crazyflie;
mod export_setpoints;
mod flatness_derivatives;
mod flatness_roundtrip;
mod flatness_special_cases;
mod flight_logs;
mod free_times;
mod fuzz;
mod hopping_control;
mod hopping_events;
mod identification;
mod lanes;
mod long_run;
mod module_graph;
mod non_finite;
mod obstacles;
mod paper_table1;
mod paper_table2;
mod planner;
mod playground;
mod publishing;
mod rate_loop;
mod resume;
mod run_harness;
mod run_mcap;
mod schema;
mod seed000_errata;
mod simulation_interface;
mod soak;
mod spring_leg_flatness;
mod spring_leg_vehicle;
mod stance_planning;
mod toy_vehicle;
mod vehicle_hopping;
