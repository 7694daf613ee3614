//! The one integration-test binary: compiler snapshots, CLI behaviour, and the world and interpreter.

mod analyze;
mod architecture;
mod cli;
mod compiler;
mod intervals;
mod learn;
mod monitor;
mod robust;
mod sweep;
mod tick;
mod trees;
mod trust;
mod warehouse;
mod world;
mod worlds;
