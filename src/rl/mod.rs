//! Reinforcement learning of `learn` actions: the environment of Definition 6 with the tree in the
//! loop, GAE, policies (plain-Rust inference and `.btp` files), and, with the `torch` feature, PPO on
//! libtorch and the training driver.

pub mod env;
pub mod gae;
#[cfg(feature = "torch")]
pub mod plot;
pub mod policy;
#[cfg(feature = "torch")]
pub mod ppo;
#[cfg(feature = "torch")]
pub mod train;
